/**
 * The messages between the main thread's Viewport and the render worker (render.worker.ts).
 * The main thread poses the figure and moves the camera; the worker owns the WebGL context on
 * the view's OffscreenCanvas, applies each frame's SceneMirror packet and draws it on its own
 * animation frame (the newest packet wins), adapting the pixel ratio to its own frame intervals.
 */
import type { RigSpec } from './Rig';

export interface InitMessage {
  type: 'init';
  canvas: OffscreenCanvas;
  width: number;
  height: number;
  /** min(devicePixelRatio, 2): the highest pixel ratio. */
  dpr: number;
  adaptive: boolean;
  /**
   * Emulated CPU slowdown for the worker's own work (1: none). The DevTools protocol's CPU
   * throttle (Emulation.setCPUThrottlingRate) does not reach workers (Chromium refuses it for a
   * worker target), so the browser test asks the worker to busy-wait (rate − 1) times each
   * frame's work inside that animation frame before drawing it, as a rate-times slower CPU would
   * take (and as the DevTools throttle busy-waits the main thread).
   */
  throttle: number;
}

export type ToWorker =
  | InitMessage
  | { type: 'figure'; spec: RigSpec; hasSensor: readonly boolean[] }
  | { type: 'size'; width: number; height: number }
  /** `seq` numbers the frames posted (from 1): 'drawn' says which one was drawn last. */
  | { type: 'frame'; packet: Float32Array; seq: number }
  | { type: 'adaptive'; on: boolean }
  | { type: 'throttle'; rate: number }
  /** false: apply each packet but only clear the canvas (the pipeline's floor; the test's). */
  | { type: 'drawScene'; on: boolean }
  | { type: 'stats'; id: number; reset: boolean };

/** The worker's figures (what the browser test and the readout read). */
export interface WorkerStats {
  /** Frames drawn since the worker started. */
  drawn: number;
  /** Packets that arrived while one was waiting (replaced before being drawn). */
  replaced: number;
  /** Animation frames with no packet waiting (the worker ticked on idle). */
  empty: number;
  ratio: number;
  changes: number;
  calls: number;
  triangles: number;
  multisampled: boolean;
  renderer: string;
  /** Since the last reset: intervals between drawn frames (ms), gaps over 500 ms (paused) left out. */
  intervalMs: number[];
  /** Since the last reset: the worker's work per drawn frame (apply + render, and the emulated
   * slowdown's wait), ms. */
  workMs: number[];
}

export type FromWorker =
  | { type: 'ready'; multisampled: boolean; renderer: string }
  | { type: 'failed'; message: string }
  | { type: 'resolution'; ratio: number; changes: number }
  /** After each of the first frames, then at most every 250 ms. */
  | { type: 'drawn'; drawn: number; seq: number; calls: number; triangles: number }
  | { type: 'stats'; id: number; stats: WorkerStats };
