/**
 * The whole `dtw` warp of `accmocap retime` from curves on one clock (DESIGN.md section 5):
 * what the command line does around dtw.ts's passes, so the page gets the same warp from the
 * same curves.
 *
 * 1. `softClip`: both curves softly clipped above SATURATION_KNEE_G (a sensor saturates where an
 *    animation's hand does not);
 * 2. a coarse warp of the activity envelopes (`refineShiftsAt` on envelopes, COARSE_LEVELS);
 * 3. DTW passes until the warp settles (dtw.ts `settle`, the ends free within `ends`);
 * 4. the polish: local shifts on the resynthesised curves (REFINE_LEVELS), the warp kept within
 *    `ends`;
 * 5. bridges over stalls (`bridgeStall`): where the polish ran ahead and then stalled, a
 *    straight stretch at the neighbours' pace replaces up to a second of the warp when that
 *    matches clearly better (BRIDGE_GAIN), polished again there only; BRIDGE_ROUNDS times;
 * 6. the pace kept at the ends (`keepPaceAtEnds`), then each end eased from (to) rest where that
 *    matches better (`easeEnds`).
 * Steps 2, 4, 5 and 6 only without pins (they would move them); a long take (> 90 s) gets the
 * quick form (two passes, the finest polish level only, no bridges, no eases).
 *
 * Curves per channel (one array of N rows per sensor pair). Python twin:
 * server/accmocap/mocap/dtw_polish.py (shared/vectors/mocap.dtw_polish).
 */
import {
  gradient,
  gridRow,
  MAX_PASSES,
  settle,
  warpEnds,
  warpKnots,
  type Anchor,
  type Curves,
} from './dtw';
import { frameRateHz, lowpassZeroPhase } from './smoothing';

/** g: |a| − 1 above which both curves are softly clipped ... */
export const SATURATION_KNEE_G = 1.0;
/** g: ... to at most KNEE + SPAN. */
export const SATURATION_SPAN_G = 0.5;
/** Hz, the envelope of a curve's activity. */
export const ACTIVE_HZ = 1.0;
/** s: the edges keepPaceAtEnds may straighten. */
export const PACE_EDGES_S: readonly number[] = [0.3];
/** s: the pace next to them. */
export const PACE_WINDOW_S = 0.5;
/** The most the straight edges may cost more, fraction. */
export const PACE_TOLERANCE = 0.05;
/** s: easeEnds tries joins this close to the warp's end ... */
export const EASE_REACH_S = 1.5;
/** s: ... this far apart. */
export const EASE_STEP_S = 0.05;
/** s: keepWithinEnds compresses this much of the warp next to an end. */
export const END_JOIN_S = 1.2;
/** Per row and unit of log speed below the mean, of the mean |measured|. */
export const SLOW_PENALTY = 0.3;
/** The polish keeps the warp under this many times its mean speed. */
export const MAX_SPEED = 2.5;
/** DTW passes of a long take. */
export const LONG_PASSES = 2;
/** s: takes longer than this get the quick form. */
export const LONG_TAKE_S = 90.0;
type Level = readonly [number, readonly number[]]; // s between knots, shifts tried (s)
export const COARSE_LEVELS: readonly Level[] = [
  [1.0, [0.256, 0.128, 0.064]],
  [0.5, [0.064, 0.032]],
];
export const REFINE_LEVELS: readonly Level[] = [
  [0.8, [0.256, 0.128]],
  [0.4, [0.128, 0.064, 0.032]],
  [0.2, [0.032, 0.016, 0.008]],
  [0.1, [0.008, 0.004]],
];
export const QUICK_REFINE_LEVELS: readonly Level[] = [[0.2, [0.008]]];
export const REFINE_ROUNDS = 3;
/** s: the lengths of warp bridgeStall may replace by a straight stretch. */
export const BRIDGE_WIDTHS_S: readonly number[] = [0.4, 0.6, 0.8, 1.0];
/** s: where a bridge may start, every this much ... */
export const BRIDGE_STEP_S = 0.1;
/** s: ... none within this of the warp's ends (keepPaceAtEnds decides there). */
export const BRIDGE_EDGE_S = 0.5;
/** A stretch is tried where its frames match at least this many times worse than the take's
 * mean ... */
export const BRIDGE_HOT = 1.2;
/** s: ... and the line moves one of them by at least this on the take's clock (a stall is
 * both; this skips 9 in 10 tries). */
export const BRIDGE_MOVE_S = 0.1;
/** The least relative gain in cost that keeps a bridge. */
export const BRIDGE_GAIN = 0.03;
/** s: how far past a bridge the shifts polish it. */
export const BRIDGE_REACH_S = 0.4;
export const BRIDGE_ROUNDS = 3;

const at = (x: ArrayLike<number>, i: number): number => x[i] as number;

/** Soft clip above SATURATION_KNEE_G towards KNEE + SPAN (a new array): a sensor clips near
 * 2.5 g per axis, where an animation's hand may reach 13 g (the pirouette); compared unclipped,
 * those frames outweighed the rest. */
export function softClip(x: ArrayLike<number>): Float64Array {
  const k = SATURATION_KNEE_G;
  const w = SATURATION_SPAN_G;
  const out = new Float64Array(x.length);
  for (let i = 0; i < x.length; i++) {
    const v = at(x, i);
    out[i] = v > k ? k + w * Math.tanh((v - k) / w) : v;
  }
  return out;
}

/** numpy.interp: piecewise linear through (xp, fp), xp increasing, ends held. */
export function interp(x: number, xp: ArrayLike<number>, fp: ArrayLike<number>): number {
  const n = xp.length;
  if (!(x > at(xp, 0))) return at(fp, 0);
  if (x >= at(xp, n - 1)) return at(fp, n - 1);
  let lo = 0;
  let hi = n - 1;
  while (hi - lo > 1) {
    const mid = (lo + hi) >> 1;
    if (at(xp, mid) <= x) lo = mid;
    else hi = mid;
  }
  const x0 = at(xp, lo);
  const f0 = at(fp, lo);
  return f0 + ((at(fp, lo + 1) - f0) * (x - x0)) / (at(xp, lo + 1) - x0);
}

/** interp(x, xp, fp) for xp strictly increasing, its bracket searched from `cursor[0]` (the
 * last call's, kept there): the same bracket and arithmetic as interp's bisection, found in a
 * step or two when x moves little between calls (a warp's rows in order). */
export function interpFrom(
  x: number,
  xp: ArrayLike<number>,
  fp: ArrayLike<number>,
  cursor: Int32Array,
): number {
  const n = xp.length;
  if (!(x > at(xp, 0))) return at(fp, 0);
  if (x >= at(xp, n - 1)) return at(fp, n - 1);
  let lo = Math.min(Math.max(cursor[0] as number, 0), n - 2);
  while (at(xp, lo + 1) <= x) lo++;
  while (at(xp, lo) > x) lo--;
  cursor[0] = lo;
  const x0 = at(xp, lo);
  const f0 = at(fp, lo);
  return f0 + ((at(fp, lo + 1) - f0) * (x - x0)) / (at(xp, lo + 1) - x0);
}

/** The take's curves on a uniform grid and how to resynthesise the clip's on it. */
export interface WarpProblem {
  /** s, the uniform grid on the take's clock (N). */
  t: ArrayLike<number>;
  /** The take's curves, low-passed and soft-clipped (P channels of N). */
  measured: Curves;
  /** Source times (N) -> the clip's curves there, low-passed and soft-clipped. */
  synthesise: (sourceT: Float64Array) => Curves;
  /** s, the clip's length. */
  durationS: number;
  /** Rows: the earliest the clip may leave its first frame, the latest it may reach its last. */
  earliestStart?: number;
  latestEnd?: number;
  /** The quick form (a take longer than LONG_TAKE_S). */
  long: boolean;
  /** Hz, the grid's rate. */
  rateHz: number;
  /** Whether the clip moves at its start, at its end: easeEnds eases only those (none unset). */
  eases?: readonly [boolean, boolean];
  /** s of the clip: an eased end comes to rest this far past the last key (0 unset). */
  restBeyondS?: number;
}

/** Mean |measured − synthesise(sourceT)| over all channels and rows. */
export function warpCost(prob: WarpProblem, sourceT: Float64Array): number {
  const c = prob.synthesise(sourceT);
  let sum = 0;
  let count = 0;
  prob.measured.forEach((m, j) => {
    const cj = c[j] as ArrayLike<number>;
    for (let i = 0; i < m.length; i++) sum += Math.abs(at(m, i) - at(cj, i));
    count += m.length;
  });
  return sum / count;
}

/** The activity envelope of each channel: |x| low-passed at ACTIVE_HZ. */
export function envelope(prob: WarpProblem, x: Curves): Float64Array[] {
  const hz = Math.min(ACTIVE_HZ, 0.45 * prob.rateHz);
  return x.map((ch) => {
    const e = new Float64Array(ch.length);
    for (let i = 0; i < e.length; i++) e[i] = Math.abs(at(ch, i));
    return lowpassZeroPhase(e, hz, prob.rateHz);
  });
}

/** Python's round() of a float that is not a half: nearest integer. */
const roundInt = (x: number): number => Math.round(x);

/**
 * Polish a dense warp on the resynthesised curves themselves: the frames around each knot
 * (every knotS) are shifted on the take's clock by ±delta (a hat-shaped shift, so the warp
 * stays increasing), every other knot at once, kept where the knot's own frames then match
 * better; delta runs through steps. With `useEnvelope`, the activity envelopes are compared;
 * with `window` [from, to] (s), only the knots inside it move.
 */
export function refineShiftsAt(
  prob: WarpProblem,
  src: Float64Array,
  knotS: number,
  steps: readonly number[],
  useEnvelope = false,
  window?: readonly [number, number],
): Float64Array {
  const t = prob.t;
  const n = t.length;
  const S = prob.durationS;
  const h = knotS;
  const start = at(t, 0) - h;
  const count = Math.ceil((at(t, n - 1) + 2 * h - start) / h);
  const knots = Float64Array.from({ length: count }, (_, i) => start + i * h);
  let shift: Float64Array = new Float64Array(count);
  const inner = new Int32Array(1);
  const outer = new Int32Array(1);
  const warpOf = (sh: ArrayLike<number>): Float64Array => {
    const out = new Float64Array(n);
    inner[0] = 0;
    outer[0] = 0;
    for (let i = 0; i < n; i++) {
      const ti = at(t, i);
      out[i] = interpFrom(ti - interpFrom(ti, knots, sh, inner), t, src, outer);
    }
    return out;
  };
  const envM = useEnvelope ? envelope(prob, prob.measured) : null;
  const owner = new Int32Array(n);
  for (let i = 0; i < n; i++) {
    owner[i] = Math.min(Math.max(roundInt((at(t, i) - start) / h), 0), count - 1);
  }
  let moving = 0;
  for (let i = 0; i < n; i++) if (at(src, i) > 0 && at(src, i) < S) moving++;
  const spanS = Math.max(moving / prob.rateHz, 1e-3);
  const meanSpeed = S / spanS;
  const topSpeed = MAX_SPEED * meanSpeed;
  let meanAbs = 0;
  let cells = 0;
  for (const m of prob.measured) {
    for (let i = 0; i < m.length; i++) meanAbs += Math.abs(at(m, i));
    cells += m.length;
  }
  const weight = (SLOW_PENALTY * meanAbs) / cells;

  const rowCost = (w: Float64Array): Float64Array => {
    const synth = prob.synthesise(w);
    const ref = envM ?? prob.measured;
    const cur = envM ? envelope(prob, synth) : synth;
    const c = new Float64Array(n);
    ref.forEach((m, j) => {
      const cj = cur[j] as ArrayLike<number>;
      for (let i = 0; i < n; i++) c[i] = (c[i] as number) + Math.abs(at(m, i) - at(cj, i));
    });
    // crawling through the clip makes its accelerations vanish (speed squared), which matches
    // a still take cheaply: a warp pays for running far below its mean speed
    const g = gradient(w, t);
    for (let i = 0; i < n; i++) {
      const wi = w[i] as number;
      if (wi > 0 && wi < S) {
        const speed = Math.max(g[i] as number, 1e-3 * meanSpeed);
        c[i] = (c[i] as number) + weight * Math.max(0, -Math.log(speed / meanSpeed));
      }
    }
    return c;
  };
  const sum = (x: Float64Array): number => x.reduce((a, b) => a + b, 0);
  const perKnot = (c: Float64Array): Float64Array => {
    const out = new Float64Array(count);
    for (let i = 0; i < n; i++) {
      const k = owner[i] as number;
      out[k] = (out[k] as number) + (c[i] as number);
    }
    return out;
  };

  const movable = (k: number): boolean =>
    window === undefined ||
    ((knots[k] as number) >= window[0] && (knots[k] as number) <= window[1]);
  let cur = rowCost(warpOf(shift));
  for (const delta of steps) {
    for (let round = 0; round < REFINE_ROUNDS; round++) {
      let changed = 0;
      for (const parity of [0, 1]) {
        const best = perKnot(cur);
        const bestD = new Float64Array(count);
        for (const d of [-delta, delta]) {
          const trial = shift.map((v, k) => (k % 2 === parity && movable(k) ? v + d : v));
          const w = warpOf(trial);
          const kCost = perKnot(rowCost(w));
          const fast = new Float64Array(count); // the warp's top speed on each knot's frames
          const g = gradient(w, t);
          for (let i = 0; i < n; i++) {
            const k = owner[i] as number;
            if ((g[i] as number) > (fast[k] as number)) fast[k] = g[i] as number;
          }
          for (let k = 0; k < count; k++) {
            if (
              k % 2 === parity &&
              movable(k) &&
              (kCost[k] as number) < (best[k] as number) - 1e-12 &&
              (fast[k] as number) <= topSpeed
            ) {
              best[k] = kCost[k] as number;
              bestD[k] = d;
            }
          }
        }
        // a knot may not shift more than half a knot spacing past its neighbours (they hold
        // still in this step), so the warp never runs backwards
        const trial = shift.map((v, k) => v + (bestD[k] as number));
        let any = false;
        for (let k = 0; k < count; k++) {
          const left = k > 0 ? (shift[k - 1] as number) : (trial[0] as number);
          const right = k + 1 < count ? (shift[k + 1] as number) : (trial[count - 1] as number);
          const tk = trial[k] as number;
          const gap = Math.max(Math.abs(tk - left), Math.abs(tk - right));
          if (!(gap <= 0.5 * h)) bestD[k] = 0;
          if (bestD[k] !== 0) any = true;
        }
        if (any) {
          const next = shift.map((v, k) => v + (bestD[k] as number));
          const c = rowCost(warpOf(next));
          if (sum(c) < sum(cur)) {
            // the knots' own frames judge; the whole take keeps it
            shift = next;
            for (let k = 0; k < count; k++) if (bestD[k] !== 0) changed++;
            cur = c;
          }
        }
      }
      if (changed === 0) break;
    }
  }
  return warpOf(shift);
}

/** refineShiftsAt on every level of REFINE_LEVELS (QUICK_REFINE_LEVELS for a long take). */
export function refineShifts(prob: WarpProblem, src: Float64Array): Float64Array {
  let out = src;
  for (const [knotS, steps] of prob.long ? QUICK_REFINE_LEVELS : REFINE_LEVELS) {
    out = refineShiftsAt(prob, out, knotS, steps);
  }
  return out;
}

/** The warp with its start (end) moved to the problem's end rows where it lies beyond, the
 * END_JOIN_S next to it compressed to fit. */
export function keepWithinEnds(prob: WarpProblem, src: Float64Array): Float64Array {
  const S = prob.durationS;
  const t = prob.t;
  const n = t.length;
  let out = src;
  const remap = (old: (ti: number) => number): Float64Array => {
    const o = new Float64Array(n);
    for (let i = 0; i < n; i++) o[i] = interp(old(at(t, i)), t, out);
    return o;
  };
  let [r0, r1] = warpEnds(out, S);
  const hi = prob.latestEnd;
  if (hi !== undefined && r1 > hi) {
    const b = at(t, r1);
    const newB = at(t, hi);
    const p = Math.max(at(t, r0), newB - END_JOIN_S);
    if (newB - p > 0.1) out = remap((ti) => (ti > p ? p + ((ti - p) * (b - p)) / (newB - p) : ti));
  }
  [r0, r1] = warpEnds(out, S);
  const lo = prob.earliestStart;
  if (lo !== undefined && r0 < lo) {
    const a = at(t, r0);
    const newA = at(t, lo);
    const p = Math.min(at(t, r1), newA + END_JOIN_S);
    if (p - newA > 0.1) out = remap((ti) => (ti < p ? p - ((p - ti) * (p - a)) / (p - newA) : ti));
  }
  return out;
}

/** The first and last stretch of the warp (each length in PACE_EDGES_S) follow the pace of the
 * PACE_WINDOW_S next to them, in a straight line, when that costs at most PACE_TOLERANCE more
 * (the cheapest kept): where the clip starts and ends the curves say little. */
export function keepPaceAtEnds(prob: WarpProblem, src: Float64Array): Float64Array {
  const S = prob.durationS;
  const t = prob.t;
  const window = Math.max(2, roundInt(PACE_WINDOW_S * prob.rateHz));
  let out: Float64Array = Float64Array.from(src);
  for (const atEnd of [true, false]) {
    let bestCost = warpCost(prob, out) * (1 + PACE_TOLERANCE);
    let best: Float64Array | null = null;
    const [r0, r1] = warpEnds(out, S);
    for (const edgeS of PACE_EDGES_S) {
      const edge = Math.max(2, roundInt(edgeS * prob.rateHz));
      if (r1 - r0 < 2 * (edge + window)) continue;
      const trial = Float64Array.from(out);
      if (atEnd) {
        const p = r1 - edge;
        const v = (at(out, p) - at(out, p - window)) / (at(t, p) - at(t, p - window));
        if (!(v > 0)) continue;
        for (let i = p; i < trial.length; i++) {
          trial[i] = Math.min(at(out, p) + v * (at(t, i) - at(t, p)), S);
        }
      } else {
        const p = r0 + edge;
        const v = (at(out, p + window) - at(out, p)) / (at(t, p + window) - at(t, p));
        if (!(v > 0)) continue;
        for (let i = 0; i <= p; i++) {
          trial[i] = Math.max(at(out, p) - v * (at(t, p) - at(t, i)), 0);
        }
      }
      const c = warpCost(prob, trial);
      if (c <= bestCost) {
        bestCost = c;
        best = trial;
      }
    }
    if (best !== null) out = best;
  }
  return out;
}

/** The integral of a speed rising from 0 to 1 over x in [0, 1] as the quintic smoothstep
 * 10x³ − 15x⁴ + 6x⁵ (a minimum-jerk ramp): 0 below 0, x⁶ − 3x⁵ + 2.5x⁴ on [0, 1], x − 1/2
 * above. */
export function easedIntegral(x: number): number {
  const u = Math.max(x, 0);
  return u < 1 ? u ** 4 * (2.5 + u * (u - 3)) : u - 0.5;
}

/** The warp with each end eased from (to) rest where that matches better: a performer starts
 * and stops at rest, which the curves hardly show. For each join row j every EASE_STEP_S within
 * EASE_REACH_S of the warp's end, the ease (easedIntegral) that meets the warp at j with its
 * value and its pace (over PACE_WINDOW_S beyond j) replaces the warp up to j; one that would
 * begin before the take (before the end rows) begins there, faster; at the start the ease from
 * the earliest row to j is tried too. The cheapest is kept where
 * it costs less than the warp; the start first, then the end; only at the ends where the clip
 * moves (`prob.eases`: a clip that starts or ends at rest needs no ease). */
export function easeEnds(prob: WarpProblem, src: Float64Array): Float64Array {
  const S = prob.durationS;
  const t = prob.t;
  const n = t.length;
  const window = Math.max(2, roundInt(PACE_WINDOW_S * prob.rateHz));
  const step = Math.max(1, roundInt(EASE_STEP_S * prob.rateHz));
  const reach = roundInt(EASE_REACH_S * prob.rateHz);
  const lo = prob.earliestStart ?? 0;
  const hi = prob.latestEnd ?? n - 1;
  const beyond = prob.restBeyondS ?? 0;
  let out: Float64Array = Float64Array.from(src);
  for (const atEnd of [false, true]) {
    if (!(prob.eases?.[atEnd ? 1 : 0] ?? false)) continue;
    const [r0, r1] = warpEnds(out, S);
    let bestCost = warpCost(prob, out);
    let best: Float64Array | null = null;
    for (let k = step; k <= reach; k += step) {
      const j = atEnd ? r1 - k : r0 + k;
      if (!(r0 + 1 < j && j < r1 - 1) || j < window || j + window > n - 1) continue;
      let v: number;
      let left: number;
      let w: number;
      if (atEnd) {
        v = (at(out, j) - at(out, j - window)) / (at(t, j) - at(t, j - window));
        left = S + beyond - at(out, j);
        w = v > 0 ? Math.min((2 * left) / v, at(t, hi) - at(t, j)) : 0;
      } else {
        v = (at(out, j + window) - at(out, j)) / (at(t, j + window) - at(t, j));
        left = at(out, j);
        w = v > 0 ? Math.min((2 * left) / v, at(t, j) - at(t, lo)) : 0;
      }
      if (!(left > 0 && w > 0)) continue;
      // at the start, also the ease from the earliest row (where the take starts moving)
      const fromLo = at(t, j) - at(t, lo);
      const widths = atEnd || fromLo <= w ? [w] : [w, fromLo];
      for (const width of widths) {
        const trial = Float64Array.from(out);
        if (atEnd) {
          const tEnd = at(t, j) + width;
          for (let i = j; i < n; i++) {
            trial[i] = Math.min(
              S + beyond - 2 * left * easedIntegral((tEnd - at(t, i)) / width),
              S,
            );
          }
        } else {
          const tStart = at(t, j) - width;
          for (let i = 0; i <= j; i++) {
            trial[i] = 2 * left * easedIntegral((at(t, i) - tStart) / width);
          }
        }
        const c = warpCost(prob, trial);
        if (c < bestCost) {
          bestCost = c;
          best = trial;
        }
      }
    }
    if (best !== null) out = best;
  }
  return out;
}

/** The dense dtw warp (source time per row) from `initial` and the DTW passes run: a coarse
 * warp of the activity, DTW passes until it settles, then the polish; the polishes only
 * without pins [row, source time], which they would move. */
export function polishedDtwWarp(
  prob: WarpProblem,
  initial: ArrayLike<number>,
  pins: readonly Anchor[],
): { sourceT: Float64Array; passes: number } {
  let start: Float64Array = Float64Array.from(initial);
  if (pins.length === 0 && !prob.long) {
    for (const [knotS, steps] of COARSE_LEVELS) {
      start = refineShiftsAt(prob, start, knotS, steps, true);
    }
  }
  const ends: { earliestStart?: number; latestEnd?: number } = {};
  if (prob.earliestStart !== undefined) ends.earliestStart = prob.earliestStart;
  if (prob.latestEnd !== undefined) ends.latestEnd = prob.latestEnd;
  const settled = settle(
    prob.t,
    prob.measured,
    prob.synthesise(start),
    start,
    prob.durationS,
    pins,
    prob.synthesise,
    { maxPasses: prob.long ? LONG_PASSES : MAX_PASSES, ends },
  );
  let dense = settled.sourceT;
  if (pins.length === 0) {
    dense = keepWithinEnds(prob, refineShifts(prob, dense));
    for (let round = 0; round < (prob.long ? 0 : BRIDGE_ROUNDS); round++) {
      const bridged = bridgeStall(prob, dense);
      if (bridged === null) break;
      dense = bridged.sourceT;
      const window: [number, number] = [
        bridged.fromS - BRIDGE_REACH_S,
        bridged.toS + BRIDGE_REACH_S,
      ];
      for (const [knotS, steps] of REFINE_LEVELS) {
        dense = refineShiftsAt(prob, dense, knotS, steps, false, window);
      }
    }
    dense = keepPaceAtEnds(prob, dense);
    if (!prob.long) dense = easeEnds(prob, dense); // each try synthesises the whole take
    dense = keepWithinEnds(prob, dense);
  }
  return { sourceT: dense, passes: settled.passes };
}

/** The warp with the straight stretch that matches best in place of its own between two rows
 * (BRIDGE_WIDTHS_S apart, starting every BRIDGE_STEP_S, BRIDGE_EDGE_S clear of where it leaves
 * 0 and reaches the clip's end; tried where the frames between match BRIDGE_HOT times worse
 * than the take's mean and the line moves one by BRIDGE_MOVE_S), and that stretch's ends (s);
 * null unless it costs at least BRIDGE_GAIN less than src. Where the sensors saturate the
 * passes can run ahead and then stall; the line follows the pace of the warp on either side
 * across it. */
export function bridgeStall(
  prob: WarpProblem,
  src: Float64Array,
): { sourceT: Float64Array; fromS: number; toS: number } | null {
  const t = prob.t;
  const [r0, r1] = warpEnds(src, prob.durationS);
  const edge = roundInt(BRIDGE_EDGE_S * prob.rateHz);
  const step = Math.max(1, roundInt(BRIDGE_STEP_S * prob.rateHz));
  const n = t.length;
  const synth = prob.synthesise(src);
  const rows = new Float64Array(n);
  prob.measured.forEach((m, j) => {
    const cj = synth[j] as ArrayLike<number>;
    for (let i = 0; i < n; i++) rows[i] = (rows[i] as number) + Math.abs(at(m, i) - at(cj, i));
  });
  const upto = new Float64Array(n + 1); // the rows' cost summed before each row
  for (let i = 0; i < n; i++) upto[i + 1] = (upto[i] as number) + (rows[i] as number);
  const hot = (BRIDGE_HOT * (upto[n] as number)) / n;
  let bestCost = (1 - BRIDGE_GAIN) * warpCost(prob, src);
  let best: { sourceT: Float64Array; fromS: number; toS: number } | null = null;
  for (const widthS of BRIDGE_WIDTHS_S) {
    const width = roundInt(widthS * prob.rateHz);
    for (let a = r0 + edge; a < r1 - edge - width + 1; a += step) {
      const b = a + width;
      const sa = at(src, a);
      const rise = at(src, b) - sa;
      if (!(rise > 0) || ((upto[b + 1] as number) - (upto[a] as number)) / (width + 1) < hot) {
        continue;
      }
      const ta = at(t, a);
      const span = at(t, b) - ta;
      const trial = Float64Array.from(src);
      let moves = 0;
      for (let i = a; i <= b; i++) {
        const v = sa + (rise * (at(t, i) - ta)) / span;
        moves = Math.max(moves, Math.abs(v - at(src, i)));
        trial[i] = v;
      }
      if (moves < (BRIDGE_MOVE_S * rise) / span) continue;
      const cost = warpCost(prob, trial);
      if (cost < bestCost) {
        bestCost = cost;
        best = { sourceT: trial, fromS: ta, toS: at(t, b) };
      }
    }
  }
  return best;
}

export interface PolishedWarpOptions {
  /** s on the take's clock: the clip may not leave its first frame before this (the take is
   * still before its motion and the clip moves from its first frame). */
  earliestStartS?: number;
  /** s: ... nor reach its last frame after this (the take is still after its motion). */
  latestEndS?: number;
  /** Whether the clip moves at its start, at its end (easeEnds). */
  eases?: readonly [boolean, boolean];
  /** s of the clip: an eased end comes to rest this far past the last key. */
  restBeyondS?: number;
}

/**
 * The `dtw` warp's knots as `accmocap retime` makes them from one start: what the peak
 * timeline calls for method `dtw`.
 *
 * @param tS a uniform grid on the take's clock, s (N rows).
 * @param measured the take's |a| − 1 (g) per paired sensor on that grid, low-passed (6 Hz);
 *   soft-clipped here.
 * @param sourceT the warp to start from on the grid (N): non-decreasing, holding 0 before the
 *   span and `durationS` after it (e.g. the smooth warp through the pairs).
 * @param durationS the clip's length, s.
 * @param pins the user's pinned pairs [take time, source time]: hard anchors.
 * @param resynthesise source times (N) -> the clip's curves on the grid shown at them (one per
 *   pair, in the order of `measured`); soft-clipped here.
 * @returns knots (takeT, sourceT), both strictly increasing, of a monotone warp (piecewise
 *   linear between them) from where the clip leaves its first frame to where it reaches its
 *   last; and the DTW passes run.
 */
export function polishedWarpFromCurves(
  tS: ArrayLike<number>,
  measured: Curves,
  sourceT: ArrayLike<number>,
  durationS: number,
  pins: readonly Anchor[],
  resynthesise: (sourceT: Float64Array) => Curves,
  options: PolishedWarpOptions = {},
): { takeT: Float64Array; sourceT: Float64Array; passes: number } {
  const n = tS.length;
  const prob: WarpProblem = {
    t: tS,
    measured: measured.map(softClip),
    synthesise: (s) => resynthesise(s).map(softClip),
    durationS,
    long: at(tS, n - 1) - at(tS, 0) > LONG_TAKE_S,
    rateHz: frameRateHz(tS),
  };
  if (options.earliestStartS !== undefined)
    prob.earliestStart = gridRow(tS, options.earliestStartS);
  if (options.latestEndS !== undefined) prob.latestEnd = gridRow(tS, options.latestEndS);
  if (options.eases !== undefined) prob.eases = options.eases;
  if (options.restBeyondS !== undefined) prob.restBeyondS = options.restBeyondS;
  const sortedPins = [...pins].sort((x, y) => x[0] - y[0] || x[1] - y[1]);
  const pinRows: Anchor[] = sortedPins.map(([pt, ps]) => [gridRow(tS, pt), ps]);
  const { sourceT: dense, passes } = polishedDtwWarp(prob, sourceT, pinRows);
  const knots = warpKnots(tS, dense, durationS, sortedPins);
  return { takeT: knots.takeT, sourceT: knots.sourceT, passes };
}
