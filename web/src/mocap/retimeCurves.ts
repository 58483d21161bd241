/**
 * The curves the peak timeline draws and pairs (issue 14 items 2–3), on each clock:
 * - the take's: Σ over the sensor↔bone pairs of the sensor's |a| − 1 (g, range-calibrated);
 * - the clip's: Σ over the same pairs of the specific force |d²x/dt² − g| / g − 1 at the point
 *   where the sensor sits on the bone (`ALONG_BONE` of the way from its start), the bone posed by
 *   the clip's keys on the session's rig (peaks.ts, chain.ts);
 * and the warp sampled into the document's `Clip.time_map` (take t → clip t). Both curves are
 * |·| − 1 so they read alike: what an accelerometer there would read, less gravity.
 *
 * No Python twin of its own: it is peaks.ts / chain.ts / warp.ts composed (each held by
 * shared/vectors); the server's retiming (accmocap.retime) composes the same twins.
 */
import { chainPositions, type ChainShape } from './chain';
import { pointSpecificForceG, sensorCurveG } from './peaks';
import { quatToMatrix } from './mat3';
import { linearWarp, SmoothWarp, type WarpMethod } from './warp';

export const ALONG_BONE = 0.5; // where a sensor sits along its bone, fraction from its start
export const TIME_MAP_HZ = 30; // a smooth warp sampled this often into the time map
export const MAX_TIME_MAP_SAMPLES = 20000;
const EPS_S = 1e-9; // a grid time this close to a knot is the knot

/**
 * Per frame, the sensor point of each bone in `bones` (global, m): 3 per bone per frame, at
 * 3·(frame·bones.length + k). quat: (x, y, z, w) per frame per rig bone (Solved.quat's layout).
 */
export function sensorPoints(
  quat: ArrayLike<number>,
  frames: number,
  shape: ChainShape,
  bones: readonly number[],
  along = ALONG_BONE,
): Float64Array {
  const B = shape.parents.length;
  const K = bones.length;
  const R = new Float64Array(9 * B);
  const start = new Float64Array(3 * B);
  const end = new Float64Array(3 * B);
  const out = new Float64Array(3 * K * frames);
  for (let f = 0; f < frames; f++) {
    for (let b = 0; b < B; b++) quatToMatrix(quat, 4 * (f * B + b), R, 9 * b);
    chainPositions(R, shape, start, end);
    for (let k = 0; k < K; k++) {
      const b = bones[k] as number;
      for (let c = 0; c < 3; c++) {
        const s = start[3 * b + c] as number;
        out[3 * (f * K + k) + c] = s + along * ((end[3 * b + c] as number) - s);
      }
    }
  }
  return out;
}

/**
 * Per frame, the orientation of each bone in `bones` (R_global_from_limb, 9 per bone per frame,
 * row-major, at 9·(frame·bones.length + k)): what the dtw's turn channel turns the points'
 * specific force into (a sensor riding the bone reads it so, up to its mounting).
 */
export function sensorBoneRotations(
  quat: ArrayLike<number>,
  frames: number,
  boneCount: number,
  bones: readonly number[],
): Float64Array {
  const K = bones.length;
  const out = new Float64Array(9 * K * frames);
  for (let f = 0; f < frames; f++) {
    for (let k = 0; k < K; k++) {
      quatToMatrix(quat, 4 * (f * boneCount + (bones[k] as number)), out, 9 * (f * K + k));
    }
  }
  return out;
}

/** The points (as sensorPoints gives them, `K` per frame at `fps`) at clip times `sourceT`. */
export function pointsAt(
  points: Float64Array,
  K: number,
  fps: number,
  sourceT: ArrayLike<number>,
): Float64Array {
  const frames = K ? points.length / (3 * K) : 0;
  const out = new Float64Array(3 * K * sourceT.length);
  for (let i = 0; i < sourceT.length; i++) {
    const f = Math.min(Math.max((sourceT[i] as number) * fps, 0), Math.max(frames - 1, 0));
    const f0 = Math.floor(f);
    const f1 = Math.min(f0 + 1, frames - 1);
    const w = f - f0;
    for (let j = 0; j < 3 * K; j++) {
      const a = points[3 * K * f0 + j] as number;
      out[3 * K * i + j] = a + w * ((points[3 * K * f1 + j] as number) - a);
    }
  }
  return out;
}

/** Σ over the K points of |d²x/dt² − g| / g − 1, the points sampled at rateHz. */
export function pointsCurveG(points: Float64Array, K: number, rateHz: number): Float64Array {
  const n = K ? points.length / (3 * K) : 0;
  const out = new Float64Array(n);
  if (n < 3) return out;
  const one = new Float64Array(3 * n);
  for (let k = 0; k < K; k++) {
    for (let i = 0; i < n; i++) {
      for (let c = 0; c < 3; c++) one[3 * i + c] = points[3 * (i * K + k) + c] as number;
    }
    const sf = pointSpecificForceG(one, rateHz);
    for (let i = 0; i < n; i++) out[i] = (out[i] as number) + (sf[i] as number) - 1;
  }
  return out;
}

/** Σ over `sensors` (0–4) of |a| − 1, from the take's columns (3·s + axis, n values in g). */
export function takeCurveG(
  columns: readonly ArrayLike<number>[],
  n: number,
  sensors: readonly number[],
): Float64Array {
  const out = new Float64Array(n);
  const xyz = new Float64Array(3 * n);
  for (const s of sensors) {
    const cx = columns[3 * s];
    const cy = columns[3 * s + 1];
    const cz = columns[3 * s + 2];
    if (!cx || !cy || !cz) continue;
    for (let i = 0; i < n; i++) {
      xyz[3 * i] = cx[i] as number;
      xyz[3 * i + 1] = cy[i] as number;
      xyz[3 * i + 2] = cz[i] as number;
    }
    const c = sensorCurveG(xyz);
    for (let i = 0; i < n; i++) out[i] = (out[i] as number) + (c[i] as number);
  }
  return out;
}

export interface SampledMap {
  take_t: number[]; // s, take clock, non-decreasing
  source_t: number[]; // s, clip clock
}

/**
 * The warp through the knots sampled for the document's time map over [first knot, last knot]:
 * a linear warp is its knots (exact); a smooth one is sampled at TIME_MAP_HZ (at most
 * MAX_TIME_MAP_SAMPLES) with every knot kept; a dense dtw warp is its knots.
 */
export function sampleWarp(
  method: WarpMethod,
  takeT: readonly number[],
  sourceT: readonly number[],
): SampledMap {
  if (method !== 'smooth' || takeT.length < 3) {
    return { take_t: [...takeT], source_t: [...sourceT] };
  }
  const warp = new SmoothWarp(takeT, sourceT);
  const t0 = takeT[0] as number;
  const t1 = takeT[takeT.length - 1] as number;
  const n = Math.min(MAX_TIME_MAP_SAMPLES, Math.max(2, Math.ceil((t1 - t0) * TIME_MAP_HZ) + 1));
  const times: number[] = [];
  let k = 1;
  for (let i = 0; i < n; i++) {
    let t = i === n - 1 ? t1 : t0 + ((t1 - t0) * i) / (n - 1);
    while (k < takeT.length - 1 && (takeT[k] as number) < t - EPS_S) {
      times.push(takeT[k++] as number);
    }
    if (k < takeT.length - 1 && Math.abs((takeT[k] as number) - t) <= EPS_S)
      t = takeT[k++] as number;
    if (times.length === 0 || t > (times[times.length - 1] as number) + EPS_S) times.push(t);
  }
  return { take_t: times, source_t: times.map((t) => warp.at(t)) };
}

/** Source time at take time t under the warp through the knots. */
export function warpAt(
  method: WarpMethod,
  takeT: readonly number[],
  sourceT: readonly number[],
  t: number,
): number {
  return method === 'smooth' && takeT.length >= 3
    ? new SmoothWarp(takeT, sourceT).at(t)
    : linearWarp(takeT, sourceT, t);
}

/** Take time at source time s under a monotone sampled map (the inverse, by straight lines). */
export function inverseAt(map: SampledMap, s: number): number {
  const { take_t: x, source_t: y } = map;
  const n = y.length;
  if (n === 0) return s;
  if (s <= (y[0] as number)) return x[0] as number;
  if (s >= (y[n - 1] as number)) return x[n - 1] as number;
  let lo = 0;
  let hi = n - 1;
  while (hi - lo > 1) {
    const mid = (lo + hi) >> 1;
    if ((y[mid] as number) <= s) lo = mid;
    else hi = mid;
  }
  const y0 = y[lo] as number;
  const dy = (y[lo + 1] as number) - y0;
  const x0 = x[lo] as number;
  return dy > 0 ? x0 + ((s - y0) / dy) * ((x[lo + 1] as number) - x0) : x0;
}
