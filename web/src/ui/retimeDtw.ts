/**
 * The peak timeline's `dtw` method: on a uniform grid over the take (its frame rate), the take's
 * |a| − 1 per paired sensor and the clip's specific force − 1 at each paired bone's sensor
 * point, resynthesised with the clip shown at the current warp's source times (so on the take's
 * clock; the points low-passed on the clip's own clock first, as accmocap.retime does), both
 * low-passed at COMPARE_HZ, then the command line's whole dtw (mocap/dtwSpan.ts `dtwFromCurves`,
 * the twin of server/accmocap/mocap/dtw_span.py: the spans the clip may play over, found by
 * pattern searches on activity envelopes; where the take is still; from each span, and from the
 * smooth warp through the pairs, dtwPolish.ts's soft clip, coarse envelope warp, DTW passes with
 * the pins as hard anchors until it settles, the polish by local shifts and the pace kept at the
 * ends; the best kept).
 * Its dense knots are thinned to TIME_MAP_HZ for the document (every pin kept).
 */
import type { Curves } from '../mocap/dtw';
import { SLOTS_PER_CYCLE } from '../dsp/signal';
import { UniformCubicSpline } from '../mocap/cubicSpline';
import { autoPairs } from '../mocap/autoPairs';
import { softClip } from '../mocap/dtwPolish';
import { dtwFromCurves } from '../mocap/dtwSpan';
import type { TimedPair } from '../mocap/pairs';
import { G_MPS2, pointAcceleration, turnCurve, turnCurveInPlace } from '../mocap/peaks';
import { pointsCurveG, takeCurveG, TIME_MAP_HZ } from '../mocap/retimeCurves';
import { SmoothWarp } from '../mocap/warp';
import { frameRateHz, lowpassZeroPhase, lowpassZeroPhase3 } from '../mocap/smoothing';
import type { Frames } from '../session/framesBinary';
import type { Span } from '../session/retiming';

const COMPARE_HZ = 6; // Hz, both curves low-passed before they are compared (accmocap.retime)
/** Hz of real time: once the span is known, the clip's points are low-passed on its own clock at
 * this cutoff under the span's pace (accmocap.retime.SOURCE_SMOOTH_HZ). */
export const SOURCE_SMOOTH_HZ = 8;
// the turn channel beside |a| − 1 (accmocap.retime TURN_HZ, TURN_WEIGHT): how fast the specific
// force turns in the sensor's (the bone's) frame, its force low-passed at TURN_HZ, weighted
export const TURN_HZ = 1.5;
export const TURN_WEIGHT = 0.4;

export interface DtwInputs {
  span: Span;
  points: Float64Array; // the clip's sensor points, 3 per point per clip frame
  K: number; // points per frame
  sensors: readonly number[]; // the take's sensor (0–4) of each point, in the same order
  clip: { fps: number };
  // each point's bone orientation per clip frame (sensorBoneRotations: 9 per point per frame,
  // global <- bone): with it, the turn channels too (as the command line compares); without,
  // |a| − 1 alone
  rotations?: Float64Array;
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

/** lowpassZeroPhase of one column (n values), each end first extended by its point reflection
 * (2 x[0] − x[k]), so a point that moves at the first (last) key keeps its velocity there
 * (accmocap.retime.lowpass_keeping_ends: the plain filter stops a clip cut mid-motion). */
export function lowpassKeepingEnds(
  x: Float64Array,
  cutoffHz: number,
  rateHz: number,
): Float64Array {
  const n = x.length;
  const pad = Math.min(n - 1, Math.ceil((3 * rateHz) / cutoffHz));
  if (pad < 1) return lowpassZeroPhase(x, cutoffHz, rateHz);
  const ext = new Float64Array(n + 2 * pad);
  const first = x[0] as number;
  const last = x[n - 1] as number;
  for (let k = 0; k < pad; k++) ext[k] = 2 * first - (x[pad - k] as number);
  ext.set(x, pad);
  for (let k = 0; k < pad; k++) ext[pad + n + k] = 2 * last - (x[n - 2 - k] as number);
  lowpassZeroPhase(ext, cutoffHz, rateHz);
  x.set(ext.subarray(pad, pad + n));
  return x;
}

/** The clip's points (frames × K × 3) low-passed on its own clock at SOURCE_SMOOTH_HZ of real
 * time under `pace` (source s per take s), their velocity kept at the ends (lowpassKeepingEnds);
 * null where there is nothing to low-pass (a cutoff at or above 0.45 of the key rate, fewer than
 * 13 keys). Twin of accmocap.retime.points_on_source_clock (shared/vectors/mocap.source_clock). */
export function pointsOnSourceClock(
  points: Float64Array,
  K: number,
  fps: number,
  pace: number,
): Float64Array | null {
  const frameCount = K ? points.length / (3 * K) : 0;
  const cutoff = SOURCE_SMOOTH_HZ / pace;
  if (!(SOURCE_SMOOTH_HZ > 0) || !(pace > 0) || cutoff >= 0.45 * fps || frameCount < 13) {
    return null;
  }
  const smooth = Float64Array.from(points);
  const column = new Float64Array(frameCount);
  for (let c = 0; c < 3 * K; c++) {
    for (let f = 0; f < frameCount; f++) column[f] = smooth[3 * K * f + c] as number;
    lowpassKeepingEnds(column, cutoff, fps);
    for (let f = 0; f < frameCount; f++) smooth[3 * K * f + c] = column[f] as number;
  }
  return smooth;
}

/** The clip "moves" at its first (last) key when a point's step there is at least this share of
 * its median step (accmocap.retime.EASE_MOVING): dtw may ease that end from (to) rest. */
export const EASE_MOVING = 0.5;
/** Keys: an eased end comes to rest this far past the clip's last key
 * (accmocap.retime.REST_BEYOND_KEYS). */
export const REST_BEYOND_KEYS = 0.5;

/** Whether the clip moves at its first and at its last key (accmocap.retime.moving_ends);
 * points: frames × K × 3. */
export function movingEnds(points: Float64Array, K: number): [boolean, boolean] {
  const F = points.length / (3 * K);
  if (F - 1 < 3) return [false, false];
  const step = (f: number, k: number): number => {
    const a = 3 * (f * K + k);
    const b = a + 3 * K;
    return Math.hypot(
      (points[b] as number) - (points[a] as number),
      (points[b + 1] as number) - (points[a + 1] as number),
      (points[b + 2] as number) - (points[a + 2] as number),
    );
  };
  let first = 0;
  let last = 0;
  for (let k = 0; k < K; k++) {
    const steps = Array.from({ length: F - 1 }, (_, f) => step(f, k)).sort((x, y) => x - y);
    const m = steps.length;
    const median =
      m % 2
        ? (steps[(m - 1) / 2] as number)
        : 0.5 * ((steps[m / 2 - 1] as number) + (steps[m / 2] as number));
    const med = Math.max(median, 1e-12);
    first = Math.max(first, step(0, k) / med);
    last = Math.max(last, step(F - 2, k) / med);
  }
  return [first >= EASE_MOVING, last >= EASE_MOVING];
}

/** Dense knots of the dtw warp thinned for the time map, or null when nothing can be compared. */
export function dtwKnotsFor(
  inputs: DtwInputs,
  frames: Frames,
  pairs: readonly TimedPair[],
): { takeT: number[]; sourceT: number[] } | null {
  const { span, points, K, sensors, clip, rotations } = inputs;
  if (!K || frames.n < 3 || !(span.endS > span.startS)) return null;
  const hz = frameRateHz(frames.t);
  const N = Math.floor((span.endS - span.startS) * hz) + 1;
  const grid = Float64Array.from({ length: N }, (_, i) => span.startS + i / hz);
  // as accmocap.retime: flagged frames left out (the first kept), and each sensor's readings
  // placed where its slots are read (a frame's t is its cycle's first edge; sensor s, 0–4, is
  // read in slots 3s..3s+2 of SLOTS_PER_CYCLE, up to 15 ms later at 60 Hz)
  const good: number[] = [];
  for (let i = 0; i < frames.n; i++) if (i === 0 || !((frames.flags[i] ?? 0) & 1)) good.push(i);
  const measured: Float64Array[] = sensors.map((s) => {
    const curve = takeCurveG(frames.columns, frames.n, [s]);
    const lateS = (3 * s + 1.5) / SLOTS_PER_CYCLE / hz;
    const t = Float64Array.from(good, (i) => (frames.t[i] as number) + lateS);
    const y = Float64Array.from(good, (i) => curve[i] as number);
    return lowpassed(resample(t, y, grid), hz);
  });
  const turns = rotations !== undefined && rotations.length === 3 * points.length;
  if (turns) {
    // the turn channels (as accmocap.retime): each axis on the grid, its turn curve, weighted
    const f = new Float64Array(3 * N);
    for (const s of sensors) {
      const lateS = (3 * s + 1.5) / SLOTS_PER_CYCLE / hz;
      const t = Float64Array.from(good, (i) => (frames.t[i] as number) + lateS);
      for (let c = 0; c < 3; c++) {
        const column = frames.columns[3 * s + c];
        const y = Float64Array.from(good, (i) => (column?.[i] as number) ?? 0);
        const on = resample(t, y, grid);
        for (let i = 0; i < N; i++) f[3 * i + c] = on[i] as number;
      }
      const curve = turnCurve(f, hz, TURN_HZ, COMPARE_HZ);
      for (let i = 0; i < N; i++) curve[i] = TURN_WEIGHT * (curve[i] as number);
      measured.push(curve);
    }
  }
  // the clip's own activity (no warp needed): its specific force − 1 per point, on its clock
  const frameCount = points.length / (3 * K);
  const perPoint = (pts: Float64Array, k: number, n: number): Float64Array => {
    const one = new Float64Array(3 * n);
    for (let i = 0; i < n; i++) {
      for (let c = 0; c < 3; c++) one[3 * i + c] = pts[3 * (i * K + k) + c] as number;
    }
    return one;
  };
  const clipCurves: Float64Array[] = Array.from({ length: K }, (_, k) =>
    pointsCurveG(perPoint(points, k, frameCount), 1, clip.fps),
  );
  // as accmocap.retime: the points as keyed until the span is known, then low-passed on the
  // clip's own clock at SOURCE_SMOOTH_HZ of real time under the span's pace (`onPace`)
  // between keys, scipy's not-a-knot cubic spline, as accmocap.retime.animation
  let shown = new UniformCubicSpline(points, 3 * K, clip.fps);
  const onPace = (pace: number): void => {
    const smooth = pointsOnSourceClock(points, K, clip.fps, pace);
    if (smooth) shown = new UniformCubicSpline(smooth, 3 * K, clip.fps);
  };
  // the points on the grid low-passed before they are differentiated, the curve after (as
  // accmocap.retime's synthesise); called once per pass and polish step (450–900 times in a
  // 30 s take's job), so its scratch (the points shown, one point's track, its acceleration,
  // its force in the bone's frame, each row's keys) is allocated once per job, not per call,
  // and the |a| − 1 and turn channels share one acceleration
  const at = new Float64Array(3 * K * N);
  const one = new Float64Array(3 * N);
  const acc = new Float64Array(3 * N);
  const cutHz = Math.min(COMPARE_HZ, 0.45 * hz);
  const boneF = turns ? new Float64Array(3 * N) : null;
  const key0 = turns ? new Int32Array(N) : null; // each row's key before, after, and where
  const key1 = turns ? new Int32Array(N) : null;
  const keyU = turns ? new Float64Array(N) : null;
  const lastKey = Math.max(frameCount - 1, 0);
  const keyed = shown; // the points as keyed (the peaks that pairs are made of)
  // |a| − 1 per point, then (withTurns, given the orientations) each point's turn channel
  const synthesise = (
    spline: UniformCubicSpline,
    sourceT: Float64Array,
    withTurns = false,
  ): Curves => {
    for (let i = 0; i < N; i++) spline.at(sourceT[i] as number, at, 3 * K * i);
    const turning =
      withTurns &&
      boneF !== null &&
      key0 !== null &&
      key1 !== null &&
      keyU !== null &&
      rotations !== undefined;
    if (turning) {
      // each bone's orientation between keys, element by element (accmocap.retime.animation)
      for (let i = 0; i < N; i++) {
        const x = Math.min(Math.max(sourceT[i] as number, 0), lastKey / clip.fps) * clip.fps;
        const f0 = Math.min(Math.max(Math.floor(x), 0), Math.max(frameCount - 2, 0));
        key0[i] = f0;
        key1[i] = Math.min(f0 + 1, lastKey);
        keyU[i] = x - f0;
      }
    }
    const accel: Float64Array[] = [];
    const turn: Float64Array[] = [];
    for (let k = 0; k < K; k++) {
      for (let i = 0; i < N; i++) {
        const from = 3 * (i * K + k);
        one[3 * i] = at[from] as number;
        one[3 * i + 1] = at[from + 1] as number;
        one[3 * i + 2] = at[from + 2] as number;
      }
      lowpassZeroPhase3(one, cutHz, hz, N);
      pointAcceleration(one, hz, acc);
      // pointSpecificForceG of one point − 1 (pointsCurveG without its copies)
      const curve = new Float64Array(N);
      for (let i = 0; i < N; i++) {
        const ax = acc[3 * i] as number;
        const ay = acc[3 * i + 1] as number;
        const az = (acc[3 * i + 2] as number) + G_MPS2;
        curve[i] = Math.sqrt(ax * ax + ay * ay + az * az) / G_MPS2 - 1;
      }
      accel.push(lowpassed(curve, hz));
      if (turning) {
        // boneSpecificForceG with the bone's rotation interpolated in place (global <- bone:
        // its transpose takes the force into the bone's frame)
        for (let i = 0; i < N; i++) {
          const fx = (acc[3 * i] as number) / G_MPS2;
          const fy = (acc[3 * i + 1] as number) / G_MPS2;
          const fz = (acc[3 * i + 2] as number) / G_MPS2 + 1;
          const u = keyU[i] as number;
          const v = 1 - u;
          const a = 9 * K * (key0[i] as number) + 9 * k;
          const b = 9 * K * (key1[i] as number) + 9 * k;
          for (let c = 0; c < 3; c++) {
            const r0 = v * (rotations[a + c] as number) + u * (rotations[b + c] as number);
            const r1 = v * (rotations[a + 3 + c] as number) + u * (rotations[b + 3 + c] as number);
            const r2 = v * (rotations[a + 6 + c] as number) + u * (rotations[b + 6 + c] as number);
            boneF[3 * i + c] = r0 * fx + r1 * fy + r2 * fz;
          }
        }
        const tc = turnCurveInPlace(boneF, hz, TURN_HZ, COMPARE_HZ, new Float64Array(N));
        for (let i = 0; i < N; i++) tc[i] = TURN_WEIGHT * (tc[i] as number);
        turn.push(tc);
      }
    }
    return [...accel, ...turn];
  };
  const resynthesise = (sourceT: Float64Array): Curves => synthesise(shown, sourceT, true);
  const pins = pairs.filter((p) => p.pinned).map((p): [number, number] => [p.take_t, p.source_t]);
  // the first start, as accmocap retime's: the smooth warp through the pairs it proposes itself
  // over the best span (mocap/autoPairs.ts, the twin of retime.auto_pairs_from) around the
  // user's pins; the page's own unpinned pairs (proposed over the whole take when the clip was
  // first chosen, from the curves on their own clocks, or thinned by hand) are not used, so a
  // take and clip with the same pins start, and end, where the command line does
  const throughPairs = (spans: readonly (readonly [number, number])[]): Float64Array | null => {
    if (!spans.length) return null;
    const [a, b] = spans[0] as readonly [number, number];
    const proposed = autoPairs(
      grid,
      measured.slice(0, K).map(softClip), // the |a| − 1 curves, one per sensor pair
      (src) => synthesise(keyed, src).map(softClip),
      hz,
      span.durationS,
      a,
      b,
      pins,
    );
    try {
      const w = new SmoothWarp(
        [a, ...proposed.map((p) => p.take_t), b],
        [0, ...proposed.map((p) => p.source_t), span.durationS],
      );
      return grid.map((t) => w.at(t));
    } catch {
      return null; // pins at or past the span's ends: the stretches alone
    }
  };
  const r = dtwFromCurves(
    grid,
    measured,
    span.durationS,
    pins,
    resynthesise,
    clipCurves,
    clip.fps,
    {
      onPace,
      throughPairs,
      eases: movingEnds(points, K),
      restBeyondS: REST_BEYOND_KEYS / clip.fps,
    },
  );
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
