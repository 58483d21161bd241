/**
 * The render worker started ahead of need: a view link knows it will draw in a worker as soon
 * as its session is read, before its frames arrive, so the worker's script loads and parses
 * (three.js again, in its own thread) meanwhile instead of after the first frames are solved.
 */
import { rendererName } from './stage';

let offscreenWebGL: boolean | null = null;

/**
 * Whether this browser can draw WebGL on an OffscreenCanvas handed to a worker (asked once, of
 * a throwaway OffscreenCanvas: a worker's WebGL is an OffscreenCanvas's).
 */
export function canDrawInWorker(): boolean {
  if (offscreenWebGL !== null) return offscreenWebGL;
  offscreenWebGL =
    typeof Worker !== 'undefined' &&
    typeof OffscreenCanvas !== 'undefined' &&
    typeof HTMLCanvasElement !== 'undefined' &&
    'transferControlToOffscreen' in HTMLCanvasElement.prototype &&
    rendererName(new OffscreenCanvas(1, 1)) !== '';
  return offscreenWebGL;
}

let spare: Worker | null = null;

function spawn(): Worker {
  return new Worker(new URL('./render.worker.ts', import.meta.url), { type: 'module' });
}

/** Start a render worker now, for the next Viewport that draws in one (no-op if it cannot). */
export function prewarmRenderWorker(): void {
  if (!spare && canDrawInWorker()) spare = spawn();
}

/** The worker started ahead, or a new one. */
export function takeRenderWorker(): Worker {
  const w = spare ?? spawn();
  spare = null;
  return w;
}
