/**
 * What the three threads of a live take say to each other. Plain data only: everything here
 * crosses a MessagePort (structured clone, typed arrays transferred).
 *
 *   audio thread (processor.ts)  --quanta-->  demux worker (demuxWorker.ts)  --frames-->  page
 *                                <--buffers--
 *                                --levels, PCM for the upload----------------------------> page
 *
 * The demultiplexer runs in a worker, not on the audio thread: its analysis of the first
 * seconds takes 0.5-4 s of CPU in one go (measured on this 2-core machine), and an audio
 * thread that stalls that long makes Chromium drop captured input (a take lost 0.85 s at the
 * lock that way). In the worker a stall only delays frames; no sample is lost.
 */
import type { DemuxStatus } from '../dsp/demux';
import type { ChannelVerdict } from './monoCheck';

export const PROCESSOR_NAME = 'accmocap-capture';

export interface ProcessorOptions {
  pcmChunkSeconds: number; // s of raw PCM per message to the page (for the upload)
  statusIntervalSeconds: number; // s between level messages (display rate, ~10/s)
}

// --- audio thread -> demux worker (over the MessageChannel the page hands both) --------------

/** One render quantum of both channels: samples [0, n) are left, [n, 2n) right. */
export interface QuantumMessage {
  type: 'quantum';
  samples: Float32Array; // 2 * frames values; sent back as a BufferReturn when used
  frames: number; // sample frames in this quantum (128)
  startFrame: number; // index of its first sample frame since the take started
  contextEndFrame: number; // the AudioContext's frame just after the quantum
}

/** The take ended: nothing follows. */
export interface EndMessage {
  type: 'end';
}

/** demux worker -> audio thread: a quantum buffer to reuse (no allocation in steady state). */
export interface BufferReturn {
  type: 'buffer';
  samples: Float32Array;
}

// --- page <-> demux worker ---------------------------------------------------------------------

export interface DemuxInit {
  type: 'init';
  port: MessagePort; // to the audio thread
  sampleRateHz: number;
  analysisSeconds: number;
  statusIntervalSeconds: number;
}

/** Frames finished by one quantum, FRAME_STRIDE numbers each (t_s, flags, 15 values). */
export interface FramesMessage {
  type: 'frames';
  frames: Float64Array; // count * FRAME_STRIDE numbers
  count: number;
  quantumEndFrame: number; // sample frame (from take start) just after the quantum that ended them
  queueMs: number; // how much later than its fastest quantum this one reached the worker
  postedAtMs: number; // performance.timeOrigin + now() when the worker posted it
}

export interface DemuxStatusMessage {
  type: 'demux-status';
  status: DemuxStatus;
}

/** The worker has decoded everything up to the end of the take. */
export interface DemuxDone {
  type: 'demux-done';
  status: DemuxStatus;
}

/** Page -> worker: what time is it there? (Wall clocks of two threads may disagree by ms.) */
export interface ClockPing {
  type: 'ping';
  sentAtMs: number; // page's performance.timeOrigin + now()
}

export interface ClockPong {
  type: 'pong';
  sentAtMs: number; // echoed
  workerAtMs: number; // worker's performance.timeOrigin + now() on receipt
}

export type ToDemux = DemuxInit | ClockPing;
export type FromDemux = FramesMessage | DemuxStatusMessage | DemuxDone | ClockPong;

// --- audio thread <-> page ---------------------------------------------------------------------

export interface Levels {
  peakFs: [number, number]; // largest |sample| per channel since the last message, full scale
  rmsFs: [number, number]; // rms per channel since the last message, full scale
}

export interface LevelsMessage {
  type: 'levels';
  verdict: ChannelVerdict;
  channels: number; // channels the worklet's input really had in the last quantum
  levels: Levels;
  capturedFrames: number; // sample frames captured since the take started
}

/** Interleaved 16-bit stereo PCM, in capture order, for the streaming WAV upload. */
export interface PcmMessage {
  type: 'pcm';
  pcm: Int16Array;
  final: boolean; // true for the answer to a 'stop' request: nothing follows
}

export type FromProcessor = LevelsMessage | PcmMessage;

export interface ConnectDemux {
  type: 'connect';
  port: MessagePort; // to the demux worker
}

/** Hand over what is buffered and stop. */
export interface StopRequest {
  type: 'stop';
}

export type ToProcessor = ConnectDemux | StopRequest;
