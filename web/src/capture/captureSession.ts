/**
 * One live take in the browser (issue 5, items 2 and 4): the line-in through getUserMedia with
 * every voice processing off and two channels asked for, an AudioContext at whatever rate the
 * device really runs (often 44.1 kHz), the capture worklet (processor.ts) on the audio thread,
 * the demultiplexer in it, its analysis in a worker (analysisWorker.ts), and the progressive
 * upload (liveUpload.ts). The page only renders what this reports.
 */
import { FRAME_STRIDE, type DemuxStatus, waitingStatus } from '../dsp/demux';
import { captureUnsupported, describeInputError } from './inputErrors';
import { LiveUpload, type LiveUploadState } from './liveUpload';
import {
  PROCESSOR_NAME,
  type AnalysisWorkerInit,
  type ConnectAnalysis,
  type FramesMessage,
  type FromProcessor,
  type Levels,
  type StopRequest,
} from './messages';
import type { ChannelVerdict } from './monoCheck';
// Bundled by Vite as a script of its own (its imports inlined), in dev and in `npm run build`.
import processorUrl from './processor.ts?worker&url';

const STATUS_INTERVAL_S = 0.1; // display rate
const STOP_TIMEOUT_MS = 10_000; // the worker may still be analysing a short take
const DATE_SAMPLES = 64; // readings of Date.now() against the page's clock (see latency())

const wallMs = () => performance.timeOrigin + performance.now();

export interface InputDevice {
  deviceId: string;
  label: string;
}

export interface LiveStatus {
  status: DemuxStatus;
  verdict: ChannelVerdict;
  channels: number; // channels the worklet really receives
  trackChannels: number | null; // what the browser says the track has, if it says
  levels: Levels;
  capturedSeconds: number; // s of audio captured so far
}

/**
 * How late a frame reaches the page after its cycle ended (issue 9's target: one render quantum
 * plus one message); the newest frame of each message.
 */
export interface FrameLatency {
  quantumMs: number; // cycle end -> end of the quantum that finished it (audio clock, exact)
  // that quantum's end on the audio clock -> the worklet posting its frames (Date.now(), whole
  // ms), beyond the least seen. The browser's, not ours: with latencyHint 0 every quantum has a
  // render callback of its own (one each 2.9 ms at 44.1 kHz), and this grows by one quantum
  // each time the browser's audio output misses a callback under CPU load (the audio clock
  // slips, the input goes on arriving and waits that much longer in the browser's queue for
  // the rest of the take; nothing is dropped). An empty worklet shows the same:
  // bench/audio_clock_probe.cjs.
  queueMs: number;
  deliveryMs: number; // the worklet's post -> the page's handler (Date.now(), whole ms, unbiased)
  totalMs: number;
}

export interface CaptureCallbacks {
  onFrames?: (frames: Float64Array, count: number, latency: FrameLatency | null) => void;
  onStatus?: (live: LiveStatus) => void;
  onUpload?: (state: LiveUploadState) => void;
}

export interface CaptureStartOptions {
  deviceId?: string | null;
  name: string;
  board?: string | null; // the board recorded with (its id): the take knows its serials
  uploadEndpoint?: string; // the tus endpoint (default the workspace's; a session's edit link's)
  analysisSeconds?: number; // default 3: the lock shows quickly
}

/** The constraints that keep the board's two signals raw (DESIGN.md section 4). */
export function captureConstraints(deviceId?: string | null): MediaStreamConstraints {
  const audio: MediaTrackConstraints & { voiceIsolation?: boolean } = {
    channelCount: { ideal: 2 },
    echoCancellation: false,
    noiseSuppression: false,
    autoGainControl: false,
    voiceIsolation: false,
  };
  if (deviceId) audio.deviceId = { exact: deviceId };
  return { audio, video: false };
}

/** The audio inputs; their labels appear once the page has permission. */
export async function listInputDevices(): Promise<InputDevice[]> {
  if (!navigator.mediaDevices?.enumerateDevices) return [];
  const devices = await navigator.mediaDevices.enumerateDevices();
  return devices
    .filter((d) => d.kind === 'audioinput')
    .map((d, i) => ({ deviceId: d.deviceId, label: d.label || `audio input ${i + 1}` }));
}

export function whyCaptureUnsupported(): string | null {
  return captureUnsupported({
    isSecureContext: window.isSecureContext,
    hasMediaDevices: Boolean(navigator.mediaDevices?.getUserMedia),
    hasAudioWorklet: typeof AudioWorkletNode !== 'undefined',
  });
}

export class CaptureSession {
  readonly sampleRateHz: number;
  readonly upload: LiveUpload;
  private readonly context: AudioContext;
  private readonly stream: MediaStream;
  private readonly node: AudioWorkletNode;
  private readonly worker: Worker;
  private readonly callbacks: CaptureCallbacks;
  private readonly trackChannels: number | null;
  private demuxStatus: DemuxStatus;
  private cycleHz: number | null = null;

  /** The board's cycle rate as the lock measured it (Hz), or null before the lock. */
  get measuredCycleHz(): number | null {
    return this.cycleHz;
  }
  private readonly pcmFlushed: Promise<void>;
  private resolvePcmFlushed!: () => void;
  private readonly demuxDone: Promise<void>;
  private resolveDemuxDone!: () => void;
  private stopping = false;
  private bestQueueMs = Infinity; // smallest (worklet's Date.now() - audio time) seen
  private dateMinusWallMs = 0; // mean of Date.now() - wallMs() here (see latency())
  private dateReadings = 0;

  /** Opens the input and starts capturing and uploading; throws an Error a person can read. */
  static async start(
    options: CaptureStartOptions,
    callbacks: CaptureCallbacks,
  ): Promise<CaptureSession> {
    const unsupported = whyCaptureUnsupported();
    if (unsupported) throw new Error(unsupported);
    let stream: MediaStream;
    try {
      stream = await navigator.mediaDevices.getUserMedia(captureConstraints(options.deviceId));
    } catch (error) {
      throw new Error(describeInputError(error));
    }
    let context: AudioContext | null = null;
    try {
      // The smallest device buffer: one render quantum per callback (Chromium 156 gives 128
      // frames for 0, 441 for 'interactive'), so the worklet runs each quantum as it arrives,
      // not in bursts of ~10 ms that would hold a finished frame back by up to three quanta.
      context = new AudioContext({ latencyHint: 0 });
      await context.audioWorklet.addModule(processorUrl);
      if (context.state === 'suspended') await context.resume();
      const node = new AudioWorkletNode(context, PROCESSOR_NAME, {
        numberOfInputs: 1,
        numberOfOutputs: 1,
        outputChannelCount: [1],
        channelCount: 2,
        channelCountMode: 'explicit',
        // A mono track is copied to both channels, which the mono check then reports.
        channelInterpretation: 'speakers',
        processorOptions: {
          statusIntervalSeconds: STATUS_INTERVAL_S,
          analysisSeconds: options.analysisSeconds ?? 3,
        },
      });
      const worker = new Worker(new URL('./analysisWorker.ts', import.meta.url), {
        type: 'module',
      });
      return new CaptureSession(context, stream, node, worker, options, callbacks);
    } catch (error) {
      stream.getTracks().forEach((t) => t.stop());
      await context?.close().catch(() => undefined);
      throw new Error(`the audio engine could not start: ${(error as Error).message ?? error}`);
    }
  }

  private constructor(
    context: AudioContext,
    stream: MediaStream,
    node: AudioWorkletNode,
    worker: Worker,
    options: CaptureStartOptions,
    callbacks: CaptureCallbacks,
  ) {
    this.context = context;
    this.stream = stream;
    this.node = node;
    this.worker = worker;
    this.callbacks = callbacks;
    this.sampleRateHz = context.sampleRate; // the real rate, whatever the device claims
    this.demuxStatus = waitingStatus(this.sampleRateHz);
    const settings = stream.getAudioTracks()[0]?.getSettings();
    this.trackChannels = typeof settings?.channelCount === 'number' ? settings.channelCount : null;
    this.pcmFlushed = new Promise((resolve) => (this.resolvePcmFlushed = resolve));
    this.demuxDone = new Promise((resolve) => (this.resolveDemuxDone = resolve));
    this.upload = new LiveUpload({
      sampleRateHz: this.sampleRateHz,
      name: options.name,
      board: options.board ?? null,
      ...(options.uploadEndpoint ? { endpoint: options.uploadEndpoint } : {}),
      onState: (state) => this.callbacks.onUpload?.(state),
    });

    // The audio thread talks to the analysis worker directly, never through this thread.
    const channel = new MessageChannel();
    const init: AnalysisWorkerInit = { type: 'init', port: channel.port2 };
    worker.postMessage(init, [channel.port2]);
    worker.onerror = (event) => {
      this.demuxStatus = {
        ...this.demuxStatus,
        state: 'no-sync',
        message: `the live decoder stopped (${event.message}); the take is still being saved`,
      };
      this.resolveDemuxDone();
    };
    const connect: ConnectAnalysis = { type: 'connect', port: channel.port1 };
    node.port.postMessage(connect, [channel.port1]);
    node.port.onmessage = (event: MessageEvent<FromProcessor>) => this.onProcessor(event.data);

    const source = context.createMediaStreamSource(stream);
    // The worklet outputs nothing; a muted gain keeps it in the rendered graph.
    const mute = context.createGain();
    mute.gain.value = 0;
    source.connect(node);
    node.connect(mute).connect(context.destination);
  }

  get deviceId(): string | null {
    return this.stream.getAudioTracks()[0]?.getSettings().deviceId ?? null;
  }

  private onProcessor(message: FromProcessor): void {
    switch (message.type) {
      case 'frames':
        this.callbacks.onFrames?.(message.frames, message.count, this.latency(message));
        break;
      case 'pcm':
        this.upload.push(message.pcm);
        if (message.final) this.resolvePcmFlushed();
        break;
      case 'demux-done':
        this.demuxStatus = message.status;
        this.resolveDemuxDone();
        break;
      case 'levels':
        this.demuxStatus = message.status;
        this.cycleHz = message.status.cycleHz;
        this.callbacks.onStatus?.({
          status: this.demuxStatus,
          verdict: message.verdict,
          channels: this.trackChannels === 1 ? 1 : message.channels,
          trackChannels: this.trackChannels,
          levels: message.levels,
          capturedSeconds: message.capturedFrames / this.sampleRateHz,
        });
        break;
    }
  }

  /**
   * The worklet has Date.now() as its only wall clock (whole ms, rounded down), the page the
   * finer performance clock. Date.now() - wallMs() read here many times averages the offset
   * between the two clocks minus half a ms; the worklet's reading is also half a ms low on
   * average, so the two halves cancel and deliveryMs is unbiased (each one +-0.5 ms).
   */
  private latency(message: FramesMessage): FrameLatency | null {
    const now = wallMs();
    if (this.dateReadings < DATE_SAMPLES) {
      this.dateReadings++;
      this.dateMinusWallMs += (Date.now() - now - this.dateMinusWallMs) / this.dateReadings;
    }
    if (this.cycleHz === null || !Number.isFinite(message.quantumEndFrame)) return null;
    const newestT = message.frames[(message.count - 1) * FRAME_STRIDE] ?? 0; // t_s: cycle start
    const cycleEndS = newestT + 1 / this.cycleHz;
    const quantumMs = (message.quantumEndFrame / this.sampleRateHz - cycleEndS) * 1000;
    // audio clock and wall clock are compared only through their difference: origins cancel
    const offsetMs = message.postedAtDateMs - (message.contextEndFrame / this.sampleRateHz) * 1000;
    if (offsetMs < this.bestQueueMs) this.bestQueueMs = offsetMs;
    const queueMs = offsetMs - this.bestQueueMs;
    const deliveryMs = now + this.dateMinusWallMs - message.postedAtDateMs;
    return { quantumMs, queueMs, deliveryMs, totalMs: quantumMs + queueMs + deliveryMs };
  }

  /** Stop capturing, send what is left and finish the upload; resolves to the recording id. */
  async stop(): Promise<string> {
    if (!this.stopping) {
      this.stopping = true;
      const stop: StopRequest = { type: 'stop' };
      this.node.port.postMessage(stop);
      // The worklet answers with its last PCM, and with its last frames once the analysis it
      // may still wait for is back; if it died, do not wait forever.
      const timeout = new Promise((r) => setTimeout(r, STOP_TIMEOUT_MS));
      await Promise.race([this.pcmFlushed, timeout]);
      this.stream.getTracks().forEach((t) => t.stop());
      void Promise.race([this.demuxDone, timeout]).then(() => this.releaseInput());
    }
    return this.upload.finish();
  }

  /** Stop and throw the take away (nothing is kept on the server). */
  async discard(): Promise<void> {
    this.stopping = true;
    this.releaseInput();
    await this.upload.abort();
  }

  /** The demultiplexer lives on the audio thread: the context closes once it is done. */
  private releaseInput(): void {
    this.stream.getTracks().forEach((t) => t.stop());
    this.node.port.onmessage = null;
    this.node.disconnect();
    this.worker.terminate();
    void this.context.close().catch(() => undefined);
  }
}
