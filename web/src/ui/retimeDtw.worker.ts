/**
 * The peak timeline's dtw off the page's main thread (retimeDtwJob.ts): a dedicated module
 * worker that answers each request with the synchronous dtwKnotsFor.
 */
import { answerDtw, type DtwRequest } from './retimeDtwJob';

// A dedicated worker's global scope, without pulling in the WebWorker lib (it clashes with DOM).
const scope = self as unknown as {
  onmessage: ((event: MessageEvent<DtwRequest>) => void) | null;
  postMessage: (message: unknown) => void;
};

scope.onmessage = (event: MessageEvent<DtwRequest>) => {
  scope.postMessage(answerDtw(event.data));
};
