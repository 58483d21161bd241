/**
 * The pairs `accmocap retime` proposes on its own, over curves (issue 14): the twin of
 * server/accmocap/retime/retime.py `auto_pairs_from` (shared/vectors/mocap.auto_pairs). The
 * take's curves on a uniform grid and the clip's shown at source times, both as dtw compares
 * them (low-passed, soft-clipped); the peaks of each summed over the sensor pairs (not smoothed
 * again), inside the span; the clip's placed on the take's clock by the linear warp through the
 * pins (the span's ends pinned), paired in order (pairs.ts), then again under the warp through
 * those pairs, closer; or, given a dense warp, by it, once, within PAIR_AGREE_S. The pins
 * are kept and win. The page's dtw starts from the smooth warp through these, as the command
 * line's does (ui/retimeDtw.ts).
 */
import type { Anchor, Curves } from './dtw';
import { interp } from './dtwPolish';
import { mergePins, proposePairs, type TimedPair } from './pairs';
import { DEFAULT_PEAK_SETTINGS, findCurvePeaks, type Peaks } from './peaks';
import { linearWarp } from './warp';

export const PAIR_TOLERANCE_S = [0.3, 0.12] as const; // the two rounds (accmocap.retime)
/** The one round under a dense warp: a pair only where the two peaks agree under it within
 * this (retime.PAIR_AGREE_S). */
export const PAIR_AGREE_S = 0.04;
export const PIN_GAP_S = 0.1;

const COMBINED = { ...DEFAULT_PEAK_SETTINGS, smoothHz: 0 };

function combinedPeaks(x: Curves, t: ArrayLike<number>, rateHz: number): Peaks {
  const n = t.length;
  const sum = new Float64Array(n);
  for (const c of x) for (let i = 0; i < n; i++) sum[i] = (sum[i] as number) + (c[i] as number);
  return findCurvePeaks(sum, rateHz, t, COMBINED);
}

/** The warp's knots: the span's ends (0 and the clip's length) and the pairs between. */
function knots(start: number, end: number, S: number, pairs: readonly TimedPair[]) {
  return {
    kt: [start, ...pairs.map((p) => p.take_t), end],
    ks: [0, ...pairs.map((p) => p.source_t), S],
  };
}

/** auto_pairs_from: (take_t, source_t, pinned) sorted by take time. */
export function autoPairs(
  t: ArrayLike<number>,
  measured: Curves,
  synthesiseKeyed: (sourceT: Float64Array) => Curves,
  rateHz: number,
  durationS: number,
  start: number,
  end: number,
  pins: readonly Anchor[],
  placedBy: Float64Array | null = null,
): TimedPair[] {
  const take = combinedPeaks(measured, t, rateHz);
  const inside = take.tS.flatMap((x, i) => (x > start && x < end ? [i] : []));
  const takeT = inside.map((i) => take.tS[i] as number);
  const takeP = inside.map((i) => take.prominence[i] as number);
  let pairs: TimedPair[] = pins.map(([pt, ps]) => ({ take_t: pt, source_t: ps, pinned: true }));
  const rounds = placedBy === null ? PAIR_TOLERANCE_S : [PAIR_AGREE_S];
  for (const tol of rounds) {
    let src = placedBy;
    if (src === null) {
      const { kt, ks } = knots(start, end, durationS, pairs);
      src = Float64Array.from(t, (x) => linearWarp(kt, ks, x));
    }
    const anim = combinedPeaks(synthesiseKeyed(src), t, rateHz);
    const aIn = anim.tS.flatMap((x, i) => (x > start && x < end ? [i] : []));
    const animT = aIn.map((i) => anim.tS[i] as number);
    const animP = aIn.map((i) => anim.prominence[i] as number);
    const idx = proposePairs(takeT, takeP, animT, animP, tol);
    const through = src;
    const proposed = idx.map(([i, j]): [number, number] => [
      takeT[i] as number,
      interp(animT[j] as number, t, through),
    ]);
    pairs = mergePins(proposed, pins, PIN_GAP_S);
  }
  return pairs;
}
