/**
 * The capture AudioWorklet (issue 5, item 2): a thin shell on the audio thread. Per render
 * quantum it hands both channels to the demultiplexer's worker (messages.ts says why that is
 * not here), checks the two channels really differ (monoCheck.ts), meters them, and collects
 * the raw PCM for the upload, posted every half second. Quantum buffers come back from the
 * worker for reuse, so in steady state process() allocates only the PCM message it posts.
 *
 * Loaded through Vite as a bundled script (`./processor.ts?worker&url`, see captureSession.ts).
 */
import { ChannelComparer } from './monoCheck';
import {
  PROCESSOR_NAME,
  type BufferReturn,
  type EndMessage,
  type LevelsMessage,
  type PcmMessage,
  type ProcessorOptions,
  type QuantumMessage,
  type ToProcessor,
} from './messages';
import { interleaveInt16 } from './wavStream';

const QUANTUM_FRAMES = 128; // Web Audio's render quantum, sample frames
const POOL_BUFFERS = 64; // quantum buffers made up front (~190 ms at 44.1 kHz in flight)
const DEFAULTS: ProcessorOptions = {
  pcmChunkSeconds: 0.5,
  statusIntervalSeconds: 0.1, // ~10 level messages a second: display rate, no faster
};

// The AudioWorkletGlobalScope, which TypeScript's DOM lib does not describe.
declare const sampleRate: number;
declare const currentFrame: number; // context frame at the start of this quantum
declare class AudioWorkletProcessor {
  readonly port: MessagePort;
  constructor(options?: { processorOptions?: Partial<ProcessorOptions> });
}
declare function registerProcessor(
  name: string,
  ctor: new (options?: { processorOptions?: Partial<ProcessorOptions> }) => AudioWorkletProcessor,
): void;

class CaptureProcessor extends AudioWorkletProcessor {
  private readonly options: ProcessorOptions;
  private readonly comparer: ChannelComparer;
  private readonly pool: Float32Array[] = []; // free quantum buffers
  private demux: MessagePort | null = null;
  private readonly pcmCapacity: number; // int16 values per PCM message
  private pcm: Int16Array; // interleaved PCM not yet posted
  private pcmUsed = 0; // int16 values of `pcm` filled
  private readonly statusEverySamples: number;
  private samplesSinceStatus = 0;
  private capturedFrames = 0; // sample frames since the take started
  private channels = 2;
  private peak: [number, number] = [0, 0];
  private sumSquares: [number, number] = [0, 0];
  private started = false; // a non-zero sample has arrived
  private stopped = false;

  constructor(options?: { processorOptions?: Partial<ProcessorOptions> }) {
    super(options);
    this.options = { ...DEFAULTS, ...(options?.processorOptions ?? {}) };
    this.comparer = new ChannelComparer(sampleRate, 1);
    for (let i = 0; i < POOL_BUFFERS; i++) this.pool.push(new Float32Array(2 * QUANTUM_FRAMES));
    this.pcmCapacity = Math.max(2, Math.round(sampleRate * this.options.pcmChunkSeconds)) * 2;
    this.pcm = new Int16Array(this.pcmCapacity + QUANTUM_FRAMES * 2);
    this.statusEverySamples = Math.round(sampleRate * this.options.statusIntervalSeconds);
    this.port.onmessage = (event: MessageEvent<ToProcessor>) => {
      const message = event.data;
      if (message.type === 'connect') {
        this.demux = message.port;
        this.demux.onmessage = (e: MessageEvent<BufferReturn>) => {
          if (e.data.samples.length === 2 * QUANTUM_FRAMES) this.pool.push(e.data.samples);
        };
      } else if (message.type === 'stop') {
        this.finish();
      }
    };
  }

  process(inputs: Float32Array[][]): boolean {
    if (this.stopped) return false;
    const input = inputs[0] ?? [];
    const left = input[0];
    if (!left) return true; // no source connected yet (or it ended): nothing to capture
    const right = input[1] ?? left; // a mono input: the check below reports it
    this.channels = input.length;
    if (right.length !== left.length || left.length > QUANTUM_FRAMES) return true;
    // The take starts once the decoder listens, so its frames and the upload share sample 0.
    if (!this.demux) return true;
    // Before the device's first buffer arrives the browser feeds exact digital zeros; a line-in
    // never gives those (it has noise), so the take starts with the first real sample.
    if (!this.started) {
      if (isDigitalSilence(left) && isDigitalSilence(right)) return true;
      this.started = true;
    }

    this.sendQuantum(left, right);
    this.comparer.add(left, right);
    this.measure(left, 0);
    this.measure(right, 1);
    this.capturedFrames += left.length;

    this.pcmUsed = interleaveInt16(left, right, this.pcm, this.pcmUsed);
    if (this.pcmUsed >= this.pcmCapacity) this.postPcm(false);

    this.samplesSinceStatus += left.length;
    if (this.samplesSinceStatus >= this.statusEverySamples) this.postLevels();
    return true;
  }

  private sendQuantum(left: Float32Array, right: Float32Array): void {
    if (!this.demux) return;
    // An empty pool means the worker is busy (its analysis): grow it, the worker catches up.
    const samples = this.pool.pop() ?? new Float32Array(2 * QUANTUM_FRAMES);
    samples.set(left, 0);
    samples.set(right, left.length);
    const message: QuantumMessage = {
      type: 'quantum',
      samples,
      frames: left.length,
      startFrame: this.capturedFrames,
      contextEndFrame: currentFrame + left.length,
    };
    this.demux.postMessage(message, [samples.buffer]);
  }

  private measure(samples: Float32Array, channel: 0 | 1): void {
    let peak = this.peak[channel];
    let sum = 0;
    for (let i = 0; i < samples.length; i++) {
      const x = samples[i] ?? 0;
      const a = x < 0 ? -x : x;
      if (a > peak) peak = a;
      sum += x * x;
    }
    this.peak[channel] = peak;
    this.sumSquares[channel] += sum;
  }

  private postLevels(): void {
    const n = Math.max(1, this.samplesSinceStatus);
    const message: LevelsMessage = {
      type: 'levels',
      verdict: this.comparer.verdict,
      channels: this.channels,
      levels: {
        peakFs: [this.peak[0], this.peak[1]],
        rmsFs: [Math.sqrt(this.sumSquares[0] / n), Math.sqrt(this.sumSquares[1] / n)],
      },
      capturedFrames: this.capturedFrames,
    };
    this.port.postMessage(message);
    this.samplesSinceStatus = 0;
    this.peak = [0, 0];
    this.sumSquares = [0, 0];
  }

  private postPcm(final: boolean): void {
    const pcm = this.pcm.slice(0, this.pcmUsed);
    const message: PcmMessage = { type: 'pcm', pcm, final };
    this.port.postMessage(message, [pcm.buffer]);
    this.pcmUsed = 0;
  }

  /** Stop: the last levels and the PCM still buffered (marked final); tell the worker. */
  private finish(): void {
    if (this.stopped) return;
    this.stopped = true;
    this.postLevels();
    this.postPcm(true);
    const end: EndMessage = { type: 'end' };
    this.demux?.postMessage(end);
  }
}

function isDigitalSilence(samples: Float32Array): boolean {
  for (let i = 0; i < samples.length; i++) if (samples[i] !== 0) return false;
  return true;
}

registerProcessor(PROCESSOR_NAME, CaptureProcessor);
