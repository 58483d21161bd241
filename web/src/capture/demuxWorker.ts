/**
 * The live demultiplexer's thread (a dedicated Worker; messages.ts says why not the audio
 * thread). Each quantum from the worklet goes through the Demultiplexer at once; the frames it
 * finishes are posted to the page in the same turn, the status at display rate. The quantum's
 * buffer goes back to the worklet for reuse.
 */
import { Demultiplexer, FRAME_STRIDE } from '../dsp/demux';
import type {
  BufferReturn,
  ClockPong,
  DemuxDone,
  DemuxInit,
  DemuxStatusMessage,
  FramesMessage,
  QuantumMessage,
  EndMessage,
  ToDemux,
} from './messages';

// The lock releases the frames of the whole analysis window at once (~180 at 60 Hz, 3 s).
const MAX_FRAMES_PER_MESSAGE = 512;

// A dedicated worker's global scope, without pulling in the WebWorker lib (it clashes with DOM).
const scope = self as unknown as {
  onmessage: ((event: MessageEvent<ToDemux>) => void) | null;
  postMessage(message: unknown, transfer?: Transferable[]): void;
};

const wallMs = () => performance.timeOrigin + performance.now();

class DemuxThread {
  private readonly demux: Demultiplexer;
  private readonly scratch = new Float64Array(MAX_FRAMES_PER_MESSAGE * FRAME_STRIDE);
  private readonly left = new Float32Array(128);
  private readonly right = new Float32Array(128);
  private readonly statusEverySamples: number;
  private samplesSinceStatus = 0;
  private bestOffsetMs = Infinity; // smallest (arrival - audio time) seen: the fastest hop

  constructor(private readonly init: DemuxInit) {
    this.demux = new Demultiplexer(init.sampleRateHz, { analysisSeconds: init.analysisSeconds });
    this.statusEverySamples = Math.round(init.sampleRateHz * init.statusIntervalSeconds);
    init.port.onmessage = (event: MessageEvent<QuantumMessage | EndMessage>) => {
      if (event.data.type === 'quantum') this.onQuantum(event.data);
      else this.onEnd();
    };
  }

  private onQuantum(q: QuantumMessage): void {
    const arrivedMs = wallMs();
    const n = q.frames;
    const left = n === this.left.length ? this.left : new Float32Array(n);
    const right = n === this.right.length ? this.right : new Float32Array(n);
    left.set(q.samples.subarray(0, n));
    right.set(q.samples.subarray(n, 2 * n));
    const back: BufferReturn = { type: 'buffer', samples: q.samples };
    this.init.port.postMessage(back, [q.samples.buffer]);

    this.demux.process(left, right);
    // Queueing behind the worker (its analysis) shows here; the audio clock and the wall clock
    // are compared only through their difference, so their origins do not matter.
    const offsetMs = arrivedMs - (q.contextEndFrame / this.init.sampleRateHz) * 1000;
    if (offsetMs < this.bestOffsetMs) this.bestOffsetMs = offsetMs;
    this.postFrames(q.startFrame + n, offsetMs - this.bestOffsetMs);

    this.samplesSinceStatus += n;
    if (this.samplesSinceStatus >= this.statusEverySamples) {
      this.samplesSinceStatus = 0;
      const message: DemuxStatusMessage = { type: 'demux-status', status: this.demux.status };
      scope.postMessage(message);
    }
  }

  private postFrames(quantumEndFrame: number, queueMs: number): void {
    let count: number;
    do {
      count = this.demux.readFrames(this.scratch, MAX_FRAMES_PER_MESSAGE);
      if (count === 0) return;
      const frames = this.scratch.slice(0, count * FRAME_STRIDE);
      const message: FramesMessage = {
        type: 'frames',
        frames,
        count,
        quantumEndFrame,
        queueMs,
        postedAtMs: wallMs(),
      };
      scope.postMessage(message, [frames.buffer]);
    } while (count === MAX_FRAMES_PER_MESSAGE);
  }

  private onEnd(): void {
    this.demux.flush();
    this.postFrames(Number.NaN, Number.NaN);
    const done: DemuxDone = { type: 'demux-done', status: this.demux.status };
    scope.postMessage(done);
    this.init.port.close();
  }
}

scope.onmessage = (event: MessageEvent<ToDemux>) => {
  const message = event.data;
  if (message.type === 'init') new DemuxThread(message);
  else if (message.type === 'ping') {
    const pong: ClockPong = { type: 'pong', sentAtMs: message.sentAtMs, workerAtMs: wallMs() };
    scope.postMessage(pong);
  }
};
