/**
 * The peak timeline's `dtw` method: on a uniform grid over the take (its frame rate), the take's
 * |a| − 1 per paired sensor and the clip's specific force − 1 at each paired bone's sensor
 * point, resynthesised with the clip shown at the current warp's source times (so on the take's
 * clock; the points low-passed on the clip's own clock first, as accmocap.retime does), both
 * low-passed at COMPARE_HZ, then the command line's whole dtw warp (mocap/dtwPolish.ts
 * `polishedWarpFromCurves`, the twin of server/accmocap/mocap/dtw_polish.py: soft clip, a
 * coarse warp of the activity envelopes, DTW passes with the pins as hard anchors until it
 * settles, the polish by local shifts, the pace kept at the ends). It starts, as
 * accmocap.retime does, from the better of the stretch over the span and the smooth warp
 * through the pairs.
 * Its dense knots are thinned to TIME_MAP_HZ for the document (every pin kept).
 */
import type { Curves } from '../mocap/dtw';
import { polishedWarpFromCurves, softClip } from '../mocap/dtwPolish';
import type { TimedPair } from '../mocap/pairs';
import { pointsAt, pointsCurveG, takeCurveG, TIME_MAP_HZ, warpAt } from '../mocap/retimeCurves';
import { frameRateHz, lowpassZeroPhase } from '../mocap/smoothing';
import type { Frames } from '../session/framesBinary';
import { timeMapOf, type Span } from '../session/retiming';

export const DTW_AVAILABLE = true;
const COMPARE_HZ = 6; // Hz, both curves low-passed before they are compared (accmocap.retime)

export interface DtwInputs {
  span: Span;
  points: Float64Array; // the clip's sensor points, 3 per point per clip frame
  K: number; // points per frame
  sensors: readonly number[]; // the take's sensor (0–4) of each point, in the same order
  clip: { fps: number };
}

/** Mean |m − c| over all channels and rows. */
function meanAbsDiff(m: Curves, c: Curves): number {
  let sum = 0;
  let count = 0;
  m.forEach((mj, j) => {
    const cj = c[j] as ArrayLike<number>;
    for (let i = 0; i < mj.length; i++) sum += Math.abs((mj[i] as number) - (cj[i] as number));
    count += mj.length;
  });
  return sum / count;
}

function lowpassed(x: Float64Array, hz: number): Float64Array {
  lowpassZeroPhase(x, Math.min(COMPARE_HZ, 0.45 * hz), hz);
  return x;
}

/** Linear interpolation of (t, y) at the grid times. */
function resample(t: ArrayLike<number>, y: ArrayLike<number>, grid: Float64Array): Float64Array {
  const out = new Float64Array(grid.length);
  let j = 0;
  for (let i = 0; i < grid.length; i++) {
    const g = grid[i] as number;
    while (j < t.length - 2 && (t[j + 1] as number) <= g) j++;
    const t0 = t[j] as number;
    const t1 = t[j + 1] as number;
    const w = t1 > t0 ? Math.min(Math.max((g - t0) / (t1 - t0), 0), 1) : 0;
    out[i] = (y[j] as number) + w * ((y[j + 1] as number) - (y[j] as number));
  }
  return out;
}

/** Dense knots of the dtw warp thinned for the time map, or null when nothing can be compared. */
export function dtwKnotsFor(
  inputs: DtwInputs,
  frames: Frames,
  pairs: readonly TimedPair[],
): { takeT: number[]; sourceT: number[] } | null {
  const { span, points, K, sensors, clip } = inputs;
  if (!K || frames.n < 3 || !(span.endS > span.startS)) return null;
  const hz = frameRateHz(frames.t);
  const N = Math.floor((span.endS - span.startS) * hz) + 1;
  const grid = Float64Array.from({ length: N }, (_, i) => span.startS + i / hz);
  const measured: Float64Array[] = sensors.map((s) =>
    lowpassed(resample(frames.t, takeCurveG(frames.columns, frames.n, [s]), grid), hz),
  );
  // the clip points low-passed on its own clock at COMPARE_HZ of real time (the span runs
  // `pace` clip seconds per take second)
  const pace = span.durationS / (span.endS - span.startS);
  const smooth = Float64Array.from(points);
  const frameCount = points.length / (3 * K);
  const column = new Float64Array(frameCount);
  for (let c = 0; c < 3 * K; c++) {
    for (let f = 0; f < frameCount; f++) column[f] = smooth[3 * K * f + c] as number;
    lowpassZeroPhase(column, Math.min(COMPARE_HZ / pace, 0.45 * clip.fps), clip.fps);
    for (let f = 0; f < frameCount; f++) smooth[3 * K * f + c] = column[f] as number;
  }
  const resynthesise = (sourceT: Float64Array): Curves => {
    const at = pointsAt(smooth, K, clip.fps, sourceT);
    const out: Float64Array[] = [];
    const one = new Float64Array(3 * N);
    for (let k = 0; k < K; k++) {
      for (let i = 0; i < N; i++) {
        for (let c = 0; c < 3; c++) one[3 * i + c] = at[3 * (i * K + k) + c] as number;
      }
      out.push(lowpassed(pointsCurveG(one, 1, hz), hz));
    }
    return out;
  };
  // as accmocap.retime: from the better of the stretch over the span (through the pins) and
  // the smooth warp through all the pairs (wrong pairs make the latter worse)
  const pinned = pairs.filter((p) => p.pinned);
  const pins = pinned.map((p): [number, number] => [p.take_t, p.source_t]);
  const sampled = (map: { take_t: number[]; source_t: number[] }): Float64Array =>
    grid.map((t) => warpAt('linear', map.take_t, map.source_t, t));
  const clipped = (s: Float64Array): Curves => resynthesise(s).map(softClip);
  const cost = (s: Float64Array): number => meanAbsDiff(measured.map(softClip), clipped(s));
  let sourceT = sampled(timeMapOf(pinned, pinned.length ? 'smooth' : 'linear', span));
  if (pairs.length > pinned.length) {
    const through = sampled(timeMapOf(pairs, 'smooth', span));
    if (cost(through) < cost(sourceT)) sourceT = through;
  }
  const r = polishedWarpFromCurves(grid, measured, sourceT, span.durationS, pins, resynthesise);
  // thinned to TIME_MAP_HZ, both ends and every pin kept
  const keep = new Set(pins.map(([t]) => t));
  const step = Math.max(1, Math.round(hz / TIME_MAP_HZ));
  const takeT: number[] = [];
  const source: number[] = [];
  r.takeT.forEach((t, i) => {
    if (i % step === 0 || i === r.takeT.length - 1 || keep.has(t)) {
      takeT.push(t);
      source.push(r.sourceT[i] as number);
    }
  });
  return { takeT, sourceT: source };
}
