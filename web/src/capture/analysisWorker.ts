/**
 * The demultiplexer's analysis, off the audio thread (messages.ts says why): a dedicated Worker
 * that answers each analysis window the worklet hands it (dsp/analysisHandoff.ts) and hands the
 * window's buffers back with the Analysis.
 */
import { answerAnalysis } from '../dsp/analysisHandoff';
import type { AnalysisWorkerInit, FromAnalysis, ToAnalysis } from './messages';

// A dedicated worker's global scope, without pulling in the WebWorker lib (it clashes with DOM).
const scope = self as unknown as {
  onmessage: ((event: MessageEvent<AnalysisWorkerInit>) => void) | null;
};

scope.onmessage = (event: MessageEvent<AnalysisWorkerInit>) => {
  const port = event.data.port;
  port.onmessage = (e: MessageEvent<ToAnalysis>) => {
    const reply: FromAnalysis = answerAnalysis(e.data);
    port.postMessage(reply, [reply.left.buffer, reply.right.buffer]);
  };
};
