/**
 * The capture AudioWorklet (issue 5 item 2, issue 9 item 7): a thin shell on the audio thread.
 * Per render quantum it feeds both channels to the demultiplexer (dsp/demux.ts) and posts the
 * frames it finished straight to the page, checks the two channels really differ
 * (monoCheck.ts), meters them, and collects the raw PCM for the upload, posted every half
 * second. The demultiplexer's analysis window goes to the analysis worker and its Analysis
 * comes back (messages.ts says why); until then, and while the stream catches up, each quantum
 * does a bounded share of the work, so process() never stalls. process() allocates only the
 * messages it posts.
 *
 * Loaded through Vite as a bundled script (`./processor.ts?worker&url`, see captureSession.ts).
 */
import type { AnalysisRequest } from '../dsp/analysisHandoff';
import { Demultiplexer, FRAME_STRIDE } from '../dsp/demux';
import {
  PROCESSOR_NAME,
  type DemuxDone,
  type FramesMessage,
  type FromAnalysis,
  type LevelsMessage,
  type PcmMessage,
  type ProcessorOptions,
  type ToProcessor,
} from './messages';
import { ChannelComparer } from './monoCheck';
import { interleaveInt16 } from './wavStream';

const QUANTUM_FRAMES = 128; // Web Audio's render quantum, sample frames
// The lock releases the frames of the whole analysis window (~180 at 60 Hz, 3 s), caught up
// 16 quanta a call: while behind, frames go out every few quanta, never more than this at once.
const MAX_FRAMES_PER_MESSAGE = 512;
const CATCH_UP_POST_EVERY = 8; // quanta between frame messages while catching up (~23 ms)
const DEFAULTS: ProcessorOptions = {
  pcmChunkSeconds: 0.5,
  statusIntervalSeconds: 0.1, // ~10 level messages a second: display rate, no faster
  analysisSeconds: 3, // the lock shows quickly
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
  private readonly demux: Demultiplexer;
  private analysis: MessagePort | null = null;
  private readonly pcmCapacity: number; // int16 values per PCM message
  private pcm: Int16Array; // interleaved PCM not yet posted
  private pcmUsed = 0; // int16 values of `pcm` filled
  private readonly statusEverySamples: number;
  private samplesSinceStatus = 0;
  private quantaSinceFrames = 0;
  private capturedFrames = 0; // sample frames since the take started
  private channels = 2;
  private peak: [number, number] = [0, 0];
  private sumSquares: [number, number] = [0, 0];
  private started = false; // a non-zero sample has arrived
  private stopped = false;
  private reportedDone = false;

  constructor(options?: { processorOptions?: Partial<ProcessorOptions> }) {
    super(options);
    this.options = { ...DEFAULTS, ...(options?.processorOptions ?? {}) };
    this.comparer = new ChannelComparer(sampleRate, 1);
    this.demux = new Demultiplexer(sampleRate, {
      analysisSeconds: this.options.analysisSeconds,
      handOff: (request: AnalysisRequest, transfer: ArrayBuffer[]) =>
        this.analysis?.postMessage(request, transfer),
    });
    this.pcmCapacity = Math.max(2, Math.round(sampleRate * this.options.pcmChunkSeconds)) * 2;
    this.pcm = new Int16Array(this.pcmCapacity + QUANTUM_FRAMES * 2);
    this.statusEverySamples = Math.round(sampleRate * this.options.statusIntervalSeconds);
    this.port.onmessage = (event: MessageEvent<ToProcessor>) => {
      const message = event.data;
      if (message.type === 'connect') {
        this.analysis = message.port;
        this.analysis.onmessage = (e: MessageEvent<FromAnalysis>) => {
          this.demux.acceptAnalysis(e.data);
          if (this.stopped) this.reportDone();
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
    // The take starts once the analysis can be handed out, so frames and upload share sample 0.
    if (!this.analysis) return true;
    // Before the device's first buffer arrives the browser feeds exact digital zeros; a line-in
    // never gives those (it has noise), so the take starts with the first real sample.
    if (!this.started) {
      if (isDigitalSilence(left) && isDigitalSilence(right)) return true;
      this.started = true;
    }

    this.demux.process(left, right);
    this.comparer.add(left, right);
    this.measure(left, 0);
    this.measure(right, 1);
    this.capturedFrames += left.length;
    this.postFrames(currentFrame + left.length);

    this.pcmUsed = interleaveInt16(left, right, this.pcm, this.pcmUsed);
    if (this.pcmUsed >= this.pcmCapacity) this.postPcm(false);

    this.samplesSinceStatus += left.length;
    if (this.samplesSinceStatus >= this.statusEverySamples) this.postLevels();
    return true;
  }

  /** The frames finished so far: at once when live, every few quanta while catching up. */
  private postFrames(contextEndFrame: number): void {
    this.quantaSinceFrames++;
    const ready = this.demux.framesReady;
    if (ready === 0) return;
    const live = this.demux.behind === 0 || this.stopped;
    if (!live && this.quantaSinceFrames < CATCH_UP_POST_EVERY) return;
    this.quantaSinceFrames = 0;
    const frames = new Float64Array(Math.min(ready, MAX_FRAMES_PER_MESSAGE) * FRAME_STRIDE);
    const count = this.demux.readFrames(frames, MAX_FRAMES_PER_MESSAGE);
    const message: FramesMessage = {
      type: 'frames',
      frames,
      count,
      // NaN for the frames decoded after the take stopped: no quantum finished them
      quantumEndFrame: Number.isFinite(contextEndFrame) ? this.capturedFrames : Number.NaN,
      contextEndFrame,
      postedAtDateMs: Date.now(),
    };
    this.port.postMessage(message, [frames.buffer]);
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
      status: this.demux.status,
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

  /** Stop: the last levels and the PCM still buffered (marked final), then the last frames. */
  private finish(): void {
    if (this.stopped) return;
    this.stopped = true;
    this.postLevels();
    this.postPcm(true);
    this.demux.flush();
    this.reportDone();
  }

  /** Once the demultiplexer has decoded everything (an analysis may still be out): say so. */
  private reportDone(): void {
    if (this.reportedDone || !this.demux.done) return;
    this.reportedDone = true;
    while (this.demux.framesReady > 0) this.postFrames(Number.NaN);
    const done: DemuxDone = { type: 'demux-done', status: this.demux.status };
    this.port.postMessage(done);
    this.analysis?.close();
  }
}

function isDigitalSilence(samples: Float32Array): boolean {
  for (let i = 0; i < samples.length; i++) if (samples[i] !== 0) return false;
  return true;
}

registerProcessor(PROCESSOR_NAME, CaptureProcessor);
