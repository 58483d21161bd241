/**
 * The analysis as a message: the live demultiplexer (demux.ts) runs on the audio thread, which
 * must never stall, while its analysis of the first seconds takes 0.5-4 s of CPU in one go
 * (measured on a 2-core machine). So the Demultiplexer hands the window out as an
 * AnalysisRequest, another thread answers it with answerAnalysis(), and the Demultiplexer takes
 * the AnalysisReply back. Both are plain data (structured clone; the window's buffers are
 * transferred there and back), so they cross a MessagePort as they are.
 */
import { analyse, UncertainStartEdge, type Analysis } from './analysis';
import type { BoardProfile } from './boardProfile';
import { DecodeError, type DecodeTrouble } from './errors';
import type { EdgeEvidence } from './startEdge';

/** One analysis window: samples [0, n) of `left` and `right` (full scale). */
export interface AnalysisRequest {
  type: 'analyse';
  attempt: number; // windows handed out before this one
  left: Float32Array;
  right: Float32Array;
  n: number; // samples of the window
  sampleRateHz: number; // Hz
  board: BoardProfile | null; // the board profile the person gave, if any
  evidence: EdgeEvidence | null; // of the earlier windows too still to tell the start edge
}

/** What the window says: an Analysis, or the one sentence why not. */
export interface AnalysisReply {
  type: 'analysis';
  attempt: number; // the request's
  analysis: Analysis | null;
  // why not; `evidence` when the window was too still to tell the start edge (pooled with the
  // next window's)
  error: { message: string; trouble: DecodeTrouble; evidence: EdgeEvidence | null } | null;
  left: Float32Array; // the request's buffers, handed back for the next window
  right: Float32Array;
}

/** Answer a request (on whichever thread may take seconds); only a decoder bug throws. */
export function answerAnalysis(request: AnalysisRequest): AnalysisReply {
  const { left, right, n, sampleRateHz, attempt, board, evidence } = request;
  try {
    const analysis = analyse(left, right, n, sampleRateHz, board, evidence);
    return { type: 'analysis', attempt, analysis, error: null, left, right };
  } catch (err) {
    if (!(err instanceof DecodeError)) throw err;
    const pooled = err instanceof UncertainStartEdge ? err.evidence : null;
    const error = { message: err.message, trouble: err.trouble, evidence: pooled };
    return { type: 'analysis', attempt, analysis: null, error, left, right };
  }
}
