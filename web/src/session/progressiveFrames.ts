/**
 * A take loaded progressively for the review page (issue 15 item 4): the first seconds of its
 * binary frames first (shared/frames-binary.md, "Ranges"), solved at once so the figure shows,
 * then the rest in growing ranges behind it, each solved as it arrives (mocap/solve.ts,
 * solveRangeInto: the same numbers as a whole solve). The arrays are allocated for the whole take
 * from the first answer's headers; frames not loaded yet have estimated times (evenly spaced
 * up to the take's last t, so a timeline and a playback clock can lay out the whole take) and
 * must not be shown: `loaded` says how many have arrived.
 */
import { loadFramesRange } from '../api/client';
import { NOMINAL_CYCLE_HZ } from '../dsp/signal';
import { frameRateHz } from '../mocap/smoothing';
import { settleFrames, solveRangeInto, type SolveBone, type Solved } from '../mocap/solve';
import type { Frames } from './framesBinary';

/** Frames in the first request: about ten seconds at the nominal rate. */
export const FIRST_FRAMES = 640;
/** The largest later request (about nine minutes at the nominal rate, 2.3 MB). */
const MAX_RANGE = 32_768;
/** Frames solved at a time (a few ms even with the CPU throttled)... */
const SOLVE_SLICE = 2048;
/**
 * ...and ms of solving before the page gets the thread back: a yield can cost a whole frame
 * where the rasteriser is slow, so not one per slice.
 */
const SOLVE_BUDGET_MS = 25;
const RETRIES = 3;

export interface ProgressiveTake {
  /** The whole take's arrays (n = every frame); only the first `loaded` hold frames yet. */
  readonly frames: Frames;
  readonly solved: Solved;
  readonly frameHz: number;
  /** Frames arrived and solved, 0..frames.n. */
  readonly loaded: number;
  /** Called after each range is in (loaded, total), and once with an error if loading stops. */
  onProgress: ((loaded: number, total: number) => void) | null;
  onError: ((message: string) => void) | null;
  /** Resolves when every frame is in (or loading stopped). */
  readonly done: Promise<void>;
}

export interface ProgressiveOptions {
  bones: readonly SolveBone[];
  /** Hz; null or out of range: no smoothing. */
  cutoffHz: number | null;
  signal?: AbortSignal;
  calibrated?: boolean;
  firstFrames?: number;
}

const pause = (ms: number) => new Promise((r) => setTimeout(r, ms));

/** Times of frames from .. n − 1 spread evenly from t[from − 1] to lastT (monotonic). */
function estimateTail(t: Float64Array, from: number, lastT: number): void {
  const n = t.length;
  if (from >= n || from === 0) return;
  const a = t[from - 1] as number;
  const step = (lastT - a) / (n - from);
  for (let i = from; i < n; i++) t[i] = a + step * (i - from + 1);
}

/** Loads the first range of recording `id` (throws as loadFramesRange does), the rest behind. */
export async function loadProgressive(
  id: string,
  options: ProgressiveOptions,
): Promise<ProgressiveTake> {
  const calibrated = options.calibrated ?? true;
  const head = await loadFramesRange(id, 0, options.firstFrames ?? FIRST_FRAMES, calibrated);
  const total = Math.max(head.total, head.frames.n);
  const n0 = head.frames.n;
  const C = head.frames.columns.length;
  const frames: Frames = {
    n: total,
    t: new Float64Array(total),
    columns: Array.from({ length: C }, () => new Float32Array(total)),
    flags: new Uint8Array(total),
    calibrated: head.frames.calibrated,
  };
  const put = (part: Frames, at: number) => {
    frames.t.set(part.t, at);
    part.columns.forEach((c, k) => (frames.columns[k] as Float32Array).set(c, at));
    frames.flags.set(part.flags, at);
  };
  put(head.frames, 0);
  estimateTail(frames.t, n0, head.lastT);
  const frameHz = n0 > 1 ? frameRateHz(head.frames.t) : NOMINAL_CYCLE_HZ; // measured
  const cutoff = options.cutoffHz;
  const solveOptions = {
    cutoffHz: cutoff !== null && cutoff > 0 && cutoff < frameHz / 2 ? cutoff : null,
    frameHz,
  };
  const B = options.bones.length;
  const solved: Solved = {
    n: total,
    bones: B,
    quat: new Float32Array(4 * B * total),
    reliability: new Float32Array(total).fill(1),
  };
  for (let i = 0; i < total * B; i++) solved.quat[4 * i + 3] = 1; // rest until loaded
  solveRangeInto(frames.columns, n0, options.bones, solveOptions, solved, 0, n0);

  const take: ProgressiveTake = {
    frames,
    solved,
    frameHz,
    loaded: n0,
    onProgress: null,
    onError: null,
    done: Promise.resolve(),
  };
  const state = take as { loaded: number; done: Promise<void> };
  const settle = settleFrames(solveOptions);

  const fetchRange = async (first: number, count: number) => {
    for (let attempt = 0; ; attempt++) {
      try {
        return await loadFramesRange(id, first, count, calibrated);
      } catch (e) {
        if (attempt + 1 >= RETRIES || options.signal?.aborted) throw e;
        await pause(500 * (attempt + 1));
      }
    }
  };

  const rest = async () => {
    let size = 8 * n0 || FIRST_FRAMES;
    let next = n0 < total ? fetchRange(n0, Math.min(size, MAX_RANGE)) : null;
    while (next) {
      const part = await next;
      if (options.signal?.aborted) return;
      const at = part.first;
      const end = Math.min(total, at + part.frames.n);
      if (part.frames.n === 0 || at !== state.loaded)
        throw new Error('the server sent frames out of order');
      size *= 2;
      // the next range is on its way while this one is solved
      next = end < total ? fetchRange(end, Math.min(size, MAX_RANGE, total - end)) : null;
      put(part.frames, at);
      estimateTail(frames.t, end, part.lastT);
      // the previous range's last frames again (now with what follows), then this range
      let since = performance.now();
      for (let a = Math.max(0, at - settle); a < end; a += SOLVE_SLICE) {
        const b = Math.min(end, a + SOLVE_SLICE);
        solveRangeInto(frames.columns, end, options.bones, solveOptions, solved, a, b);
        if (performance.now() - since > SOLVE_BUDGET_MS) {
          await pause(0);
          if (options.signal?.aborted) return;
          since = performance.now();
        }
      }
      // shown up to the end: its last `settle` frames are solved again with the next range
      state.loaded = end;
      take.onProgress?.(end, total);
    }
  };
  state.done =
    n0 < total
      ? rest().catch((e: unknown) => {
          if (options.signal?.aborted) return;
          take.onError?.(
            `frames after ${(frames.t[state.loaded - 1] ?? 0).toFixed(1)} s could not be loaded ` +
              `(${e instanceof Error ? e.message : String(e)}): reload the page to try again`,
          );
        })
      : Promise.resolve();
  return take;
}
