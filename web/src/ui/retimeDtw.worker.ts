/**
 * The peak timeline's dtw off the page's main thread (retimeDtwJob.ts): one module worker for
 * the page, holding the take's frames and the clip's points between jobs, answering each job
 * with the synchronous dtwKnotsFor.
 */
import { DtwWorkerState, type DtwRequest } from './retimeDtwJob';

// A dedicated worker's global scope, without pulling in the WebWorker lib (it clashes with DOM).
const scope = self as unknown as {
  onmessage: ((event: MessageEvent<DtwRequest>) => void) | null;
  postMessage: (message: unknown) => void;
};

const state = new DtwWorkerState();
scope.onmessage = (event: MessageEvent<DtwRequest>) => {
  scope.postMessage(state.answer(event.data));
};
