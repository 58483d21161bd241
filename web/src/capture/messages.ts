/**
 * What the three threads of a live take say to each other. Plain data only: everything here
 * crosses a MessagePort (structured clone, typed arrays transferred).
 *
 *   audio thread (processor.ts)  --analysis window-->  analysis worker (analysisWorker.ts)
 *                                <--the Analysis-----
 *                                --frames, status, levels, PCM for the upload-->  page
 *
 * The demultiplexer runs on the audio thread, so a frame reaches the page one message after the
 * render quantum that finished it. Its analysis of the first seconds does not: it takes 0.5-4 s
 * of CPU in one go (measured on this 2-core machine), and an audio thread that stalls that long
 * makes Chromium drop captured input (a take lost 0.85 s at the lock that way). So the window
 * goes to a worker (dsp/analysisHandoff.ts) and the audio thread keeps buffering meanwhile.
 */
import type { AnalysisReply, AnalysisRequest } from '../dsp/analysisHandoff';
import type { DemuxStatus } from '../dsp/demux';
import type { ChannelVerdict } from './monoCheck';

export const PROCESSOR_NAME = 'accmocap-capture';

export interface ProcessorOptions {
  pcmChunkSeconds: number; // s of raw PCM per message to the page (for the upload)
  statusIntervalSeconds: number; // s between level and status messages (display rate, ~10/s)
  analysisSeconds: number; // s of audio the demultiplexer's analysis looks at
}

// --- audio thread <-> analysis worker (over the MessageChannel the page hands both) -----------

export type ToAnalysis = AnalysisRequest;
export type FromAnalysis = AnalysisReply;

/** Page -> analysis worker: the port to the audio thread. */
export interface AnalysisWorkerInit {
  type: 'init';
  port: MessagePort;
}

// --- audio thread -> page ----------------------------------------------------------------------

/** Frames readable after one render quantum, FRAME_STRIDE numbers each (t_s, flags, 15 values). */
export interface FramesMessage {
  type: 'frames';
  frames: Float64Array; // count * FRAME_STRIDE numbers
  count: number;
  quantumEndFrame: number; // sample frame (from take start) just after the quantum that ended them
  contextEndFrame: number; // the AudioContext's frame just after that quantum
  // Date.now() when posted: the worklet's only wall clock (whole ms; the AudioWorkletGlobalScope
  // has no `performance`)
  postedAtDateMs: number;
}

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
  status: DemuxStatus; // the demultiplexer's
}

/** Interleaved 16-bit stereo PCM, in capture order, for the streaming WAV upload. */
export interface PcmMessage {
  type: 'pcm';
  pcm: Int16Array;
  final: boolean; // true for the answer to a 'stop' request: nothing follows
}

/** Everything captured is decoded (after a 'stop'; its last frames came before this). */
export interface DemuxDone {
  type: 'demux-done';
  status: DemuxStatus;
}

export type FromProcessor = FramesMessage | LevelsMessage | PcmMessage | DemuxDone;

// --- page -> audio thread ----------------------------------------------------------------------

export interface ConnectAnalysis {
  type: 'connect';
  port: MessagePort; // to the analysis worker
}

/** Hand over what is buffered and stop. */
export interface StopRequest {
  type: 'stop';
}

export type ToProcessor = ConnectAnalysis | StopRequest;
