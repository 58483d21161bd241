/**
 * Constrained dynamic time warping of two curves on one clock, and the monotone warp it is
 * smoothed into (DESIGN.md section 5, retiming): method `dtw` of the retiming warps.
 *
 * - `bandedDtw(measured, synthesised, band, anchors, stepPenalty)`: row i of the measured
 *   curves is matched to column k(i) = i + offset(i) of the synthesised ones; every row
 *   advances by one and the column by 0, 1 or 2 (a step other than 1 costs `stepPenalty`),
 *   within |offset| <= band; anchors [row, offset] are hard, ends without one are free. The
 *   cost of a cell is the sum over channels of |m − c|.
 * - `monotoneWarp(tS, sourceT, anchors, smoothHz)`: the matched source times low-passed, kept
 *   above a small positive speed and rescaled between anchors so each holds exactly.
 * - `dtwPass`, `settle` (passes under a resynthesis while the match improves: "iterate until
 *   it settles"), `warpKnots`, and `dtwWarpFromCurves`, the whole of it from curves on one
 *   clock: the entry point of the peak timeline's `dtw` method.
 *
 * Curves are given per channel (one array of N rows per sensor pair), where the Python twin
 * takes (N, P) arrays. Python twin: server/accmocap/mocap/dtw.py (shared/vectors/mocap.dtw).
 */
import { frameRateHz, lowpassZeroPhase } from './smoothing';

/** The warp's slowest speed, as a fraction of its mean speed between anchors. */
export const MIN_SPEED = 0.05;
/** s: the band of the first pass, of later ones. */
export const BANDS_S: readonly number[] = [0.6, 0.25];
/** A step off the diagonal costs this fraction of the mean |measured|. */
export const STEP_PENALTY = 0.05;
/** Hz, the warp's own low-pass: pace changes slower than steps. */
export const SMOOTH_HZ = 2.0;
export const MAX_PASSES = 6;
/** s on the take's clock: a pass that moves no row more than this settles the warp. */
export const SETTLED_S = 0.002;

/** [row, offset] for bandedDtw; [row, source time] for monotoneWarp and the pins of a pass. */
export type Anchor = readonly [number, number];
/** Curves per channel: one array of N rows per sensor pair. */
export type Curves = readonly ArrayLike<number>[];
/** Source times (N) -> the clip's curves shown at them (per channel, N rows each). */
export type Resynthesise = (sourceT: Float64Array) => Curves;

const at = (x: ArrayLike<number>, i: number): number => x[i] as number;

/** numpy.searchsorted on a non-decreasing array: the first index with x >= v (`left`) or
 * x > v (`right`). */
export function searchSorted(x: ArrayLike<number>, v: number, side: 'left' | 'right'): number {
  let lo = 0;
  let hi = x.length;
  while (lo < hi) {
    const mid = (lo + hi) >> 1;
    const below = side === 'left' ? at(x, mid) < v : at(x, mid) <= v;
    if (below) lo = mid + 1;
    else hi = mid;
  }
  return lo;
}

const clampInt = (v: number, lo: number, hi: number): number => Math.min(Math.max(v, lo), hi);

/** The offset (N) of the best path over all N rows; measured, synthesised: P channels of N.
 * Throws a RangeError when an anchor lies outside the band or the anchors cannot be joined. */
export function bandedDtw(
  measured: Curves,
  synthesised: Curves,
  band: number,
  anchors: readonly Anchor[],
  stepPenalty = 0,
): Int32Array {
  const channels = measured.length;
  if (channels === 0 || synthesised.length !== channels) {
    throw new RangeError('DTW needs as many synthesised as measured curves, at least one');
  }
  const n = (measured[0] as ArrayLike<number>).length;
  const width = 2 * band + 1;
  const cost = new Float64Array(n * width);
  for (let j = 0; j < channels; j++) {
    const m = measured[j] as ArrayLike<number>;
    const c = synthesised[j] as ArrayLike<number>;
    for (let r = 0; r < n; r++) {
      const mr = at(m, r);
      for (let w = 0; w < width; w++) {
        const col = r + w - band;
        const i = r * width + w;
        cost[i] = (cost[i] as number) + Math.abs(mr - at(c, clampInt(col, 0, n - 1)));
      }
    }
  }
  for (let r = 0; r < n; r++) {
    for (let w = 0; w < width; w++) {
      const col = r + w - band;
      if (col < 0 || col >= n) cost[r * width + w] = Infinity;
    }
  }
  const forced = new Map<number, number>();
  for (const [r, o] of anchors) forced.set(Math.trunc(r), Math.trunc(o));
  for (const o of forced.values()) {
    if (Math.abs(o) > band) throw new RangeError('an anchor lies outside the band');
  }
  // D[r, o]: the cheapest path to row r, offset o
  const D = new Float64Array(n * width);
  for (let w = 0; w < width; w++) D[w] = cost[w] as number;
  const first = forced.get(0);
  if (first !== undefined) {
    for (let w = 0; w < width; w++) if (w !== first + band) D[w] = Infinity;
  }
  for (let r = 1; r < n; r++) {
    const p = (r - 1) * width;
    const q = r * width;
    for (let w = 0; w < width; w++) {
      let best = D[p + w] as number;
      const up = w + 1 < width ? (D[p + w + 1] as number) + stepPenalty : Infinity;
      if (up < best) best = up;
      const down = w > 0 ? (D[p + w - 1] as number) + stepPenalty : Infinity;
      if (down < best) best = down;
      D[q + w] = best + (cost[q + w] as number);
    }
    const o = forced.get(r);
    if (o !== undefined) {
      const keep = D[q + o + band] as number;
      for (let w = 0; w < width; w++) D[q + w] = Infinity;
      D[q + o + band] = keep;
    }
  }
  const last = (n - 1) * width;
  let arg = 0;
  for (let w = 1; w < width; w++) if ((D[last + w] as number) < (D[last + arg] as number)) arg = w;
  if (!Number.isFinite(D[last + arg] as number)) {
    throw new RangeError('the anchors cannot be joined within the band');
  }
  let o = arg - band;
  const out = new Int32Array(n);
  for (let r = n - 1; r > 0; r--) {
    out[r] = o;
    const p = (r - 1) * width;
    const k = o + band;
    const same = D[p + k] as number;
    const stood = k + 1 < width ? (D[p + k + 1] as number) + stepPenalty : Infinity;
    const jumped = k > 0 ? (D[p + k - 1] as number) + stepPenalty : Infinity;
    if (stood < same && stood <= jumped) o += 1;
    else if (jumped < same && jumped < stood) o -= 1;
  }
  out[0] = o;
  return out;
}

/** A strictly increasing warp through the anchors [row, source time], close to sourceT; rows
 * before the first and after the last anchor hold the anchor's source time. */
export function monotoneWarp(
  tS: ArrayLike<number>,
  sourceT: ArrayLike<number>,
  anchors: readonly Anchor[],
  smoothHz: number,
): Float64Array {
  const s = Float64Array.from(sourceT);
  const sorted = [...anchors].sort((x, y) => x[0] - y[0] || x[1] - y[1]);
  const frameHz = frameRateHz(tS);
  const [first, s0] = sorted[0] as Anchor;
  const [last, sN] = sorted[sorted.length - 1] as Anchor;
  if (smoothHz > 0 && last - first > 12) {
    lowpassZeroPhase(s.subarray(first, last + 1), Math.min(smoothHz, 0.45 * frameHz), frameHz);
  }
  const out = new Float64Array(s.length);
  out.fill(s0, 0, first + 1);
  out.fill(sN, last);
  for (let k = 0; k + 1 < sorted.length; k++) {
    const [a, sa] = sorted[k] as Anchor;
    const [b, sb] = sorted[k + 1] as Anchor;
    if (b <= a) continue;
    const mean = (sb - sa) / (b - a);
    const steps = new Float64Array(b - a);
    let sum = 0;
    for (let i = 0; i < b - a; i++) {
      const d = Math.max((s[a + i + 1] as number) - (s[a + i] as number), MIN_SPEED * mean);
      steps[i] = d;
      sum += d;
    }
    const scale = (sb - sa) / sum;
    out[a] = sa;
    let acc = sa;
    for (let i = 0; i < b - a; i++) {
      acc += (steps[i] as number) * scale;
      out[a + i + 1] = acc;
    }
    out[b] = sb;
  }
  return out;
}

/** The row of the uniform grid tS nearest to atS (clamped), halves rounded up. */
export function gridRow(tS: ArrayLike<number>, atS: number): number {
  const rate = frameRateHz(tS);
  return clampInt(Math.floor((atS - at(tS, 0)) * rate + 0.5), 0, tS.length - 1);
}

function bandRows(tS: ArrayLike<number>, bandS: number): number {
  return Math.max(2, Math.floor(bandS * frameRateHz(tS) + 0.5));
}

/** Mean |x| over all channels and rows. */
function meanAbs(x: Curves): number {
  let sum = 0;
  let count = 0;
  for (const c of x) {
    for (let i = 0; i < c.length; i++) sum += Math.abs(at(c, i));
    count += c.length;
  }
  return sum / count;
}

/** Mean |m − c| over all channels and rows. */
function meanAbsDiff(m: Curves, c: Curves): number {
  let sum = 0;
  let count = 0;
  m.forEach((mj, j) => {
    const cj = c[j];
    if (!cj || cj.length !== mj.length) {
      throw new RangeError('resynthesised curves must match the measured ones, channel by row');
    }
    for (let i = 0; i < mj.length; i++) sum += Math.abs(at(mj, i) - at(cj, i));
    count += mj.length;
  });
  return sum / count;
}

/** numpy.gradient(y, x): second-order central differences inside, one-sided at the ends. */
export function gradient(y: ArrayLike<number>, x: ArrayLike<number>): Float64Array {
  const n = y.length;
  const out = new Float64Array(n);
  if (n < 2) return out;
  out[0] = (at(y, 1) - at(y, 0)) / (at(x, 1) - at(x, 0));
  out[n - 1] = (at(y, n - 1) - at(y, n - 2)) / (at(x, n - 1) - at(x, n - 2));
  for (let i = 1; i < n - 1; i++) {
    const hs = at(x, i) - at(x, i - 1);
    const hd = at(x, i + 1) - at(x, i);
    out[i] =
      (hs * hs * at(y, i + 1) + (hd * hd - hs * hs) * at(y, i) - hd * hd * at(y, i - 1)) /
      (hs * hd * (hd + hs));
  }
  return out;
}

export interface DtwPassResult {
  /** The new warp: source time per row. */
  sourceT: Float64Array;
  /** The rows where it leaves 0 and reaches the clip's duration. */
  r0: number;
  r1: number;
}

/** Rows the warp may not leave the clip's first frame before (`earliestStart`) nor reach its
 * last after (`latestEnd`): where the take is still, the match is arbitrary. */
export interface EndRows {
  earliestStart?: number;
  latestEnd?: number;
}

/** One pass: `synthesised` is the clip's curve shown at `sourceT` (the current warp, a
 * non-decreasing source time per row); the measured curve is aligned to it by bandedDtw, the
 * pins [row, source time] as anchors, and the matched source times smoothed to a monotone
 * warp. The ends are free: they move with the match, within `ends` where given. */
export function dtwPass(
  tS: ArrayLike<number>,
  measured: Curves,
  synthesised: Curves,
  sourceT: ArrayLike<number>,
  durationS: number,
  pins: readonly Anchor[],
  band: number,
  stepPenalty: number,
  smoothHz: number,
  ends: EndRows = {},
): DtwPassResult {
  const n = tS.length;
  const anchors: Anchor[] = pins.map(([r, s]) => {
    const col = clampInt(searchSorted(sourceT, s, 'left'), 0, n - 1);
    return [r, clampInt(col - r, -band, band)];
  });
  const offset = bandedDtw(measured, synthesised, band, anchors, stepPenalty);
  const matched = new Float64Array(n);
  for (let i = 0; i < n; i++)
    matched[i] = at(sourceT, clampInt(i + (offset[i] as number), 0, n - 1));
  let r0 = Math.max(searchSorted(matched, 0, 'right') - 1, 0);
  let r1 = Math.min(searchSorted(matched, durationS, 'left'), n - 1);
  if (ends.earliestStart !== undefined) r0 = Math.max(r0, ends.earliestStart);
  if (ends.latestEnd !== undefined) r1 = Math.min(r1, ends.latestEnd);
  if (r1 - r0 < 2) {
    r0 = 0;
    r1 = n - 1;
  }
  const anchorSrc: Anchor[] = [
    [r0, 0],
    [r1, durationS],
  ];
  for (const [r, s] of pins) if (r0 < r && r < r1) anchorSrc.push([r, s]);
  return { sourceT: monotoneWarp(tS, matched, anchorSrc, smoothHz), r0, r1 };
}

/** The rows where a dense warp leaves the first frame (its last row at 0) and reaches the
 * last (its first row at durationS). */
export function warpEnds(sourceT: ArrayLike<number>, durationS: number): [number, number] {
  const n = sourceT.length;
  return [
    Math.max(searchSorted(sourceT, 0, 'right') - 1, 0),
    Math.min(searchSorted(sourceT, durationS - 1e-9, 'left'), n - 1),
  ];
}

export interface SettleOptions {
  bandsS?: readonly number[];
  /** The step penalty as a fraction of the mean |measured|. */
  penalty?: number;
  smoothHz?: number;
  maxPasses?: number;
  settledS?: number;
  ends?: EndRows;
}

/** DTW passes until the warp settles: pass k (band `bandsS[k]`, the last one repeated) is kept
 * while the clip resynthesised under it matches the measured curve better (mean |difference|);
 * a pass that does not ends the iteration, and so does one that moves no row by more than
 * `settledS` on the take's clock. Returns the best warp and the passes run. */
export function settle(
  tS: ArrayLike<number>,
  measured: Curves,
  synthesised: Curves,
  sourceT: ArrayLike<number>,
  durationS: number,
  pins: readonly Anchor[],
  resynthesise: Resynthesise,
  options: SettleOptions = {},
): { sourceT: Float64Array; passes: number } {
  const bands = options.bandsS ?? BANDS_S;
  const penalty = options.penalty ?? STEP_PENALTY;
  const smoothHz = options.smoothHz ?? SMOOTH_HZ;
  const maxPasses = options.maxPasses ?? MAX_PASSES;
  const settledS = options.settledS ?? SETTLED_S;
  let src: Float64Array = Float64Array.from(sourceT);
  let synth = synthesised;
  const scale = meanAbs(measured) + 1e-9;
  let bestCost = meanAbsDiff(measured, synth);
  let passes = 0;
  for (let k = 0; k < maxPasses; k++) {
    const band = bandRows(tS, bands[Math.min(k, bands.length - 1)] as number);
    const next: Float64Array = dtwPass(
      tS,
      measured,
      synth,
      src,
      durationS,
      pins,
      band,
      penalty * scale,
      smoothHz,
      options.ends,
    ).sourceT;
    const slope = gradient(next, tS);
    let moved = 0;
    for (let i = 0; i < next.length; i++) {
      const m =
        Math.abs((next[i] as number) - (src[i] as number)) / Math.max(slope[i] as number, 1e-3);
      if (m > moved) moved = m;
    }
    passes += 1;
    const nextSynth = resynthesise(next);
    const cost = meanAbsDiff(measured, nextSynth);
    if (cost >= bestCost) break; // a pass that does not match better ends the iteration
    src = next;
    synth = nextSynth;
    bestCost = cost;
    if (moved < settledS) break;
  }
  return { sourceT: src, passes };
}

/** Knots of a dense warp, both strictly increasing: the rows from where it leaves 0 to where
 * it reaches durationS, each pin's own row replaced by the pin [take time, source time]
 * exactly, and rows that do not advance the source time dropped. */
export function warpKnots(
  tS: ArrayLike<number>,
  sourceT: ArrayLike<number>,
  durationS: number,
  pins: readonly Anchor[],
): { takeT: Float64Array; sourceT: Float64Array } {
  const [r0, r1] = warpEnds(sourceT, durationS);
  const len = r1 - r0 + 1;
  const kt = new Float64Array(len);
  const ks = new Float64Array(len);
  for (let i = 0; i < len; i++) {
    kt[i] = at(tS, r0 + i);
    ks[i] = at(sourceT, r0 + i);
  }
  for (const [pt, ps] of pins) {
    const r = gridRow(tS, pt) - r0;
    if (0 < r && r < len - 1) {
      kt[r] = pt;
      ks[r] = ps;
    }
  }
  const takeT: number[] = [];
  const source: number[] = [];
  let top = -Infinity; // the highest source time before row i
  for (let i = 0; i < len; i++) {
    const s = ks[i] as number;
    if (s > top) {
      takeT.push(kt[i] as number);
      source.push(s);
    }
    top = Math.max(top, s);
  }
  return { takeT: Float64Array.from(takeT), sourceT: Float64Array.from(source) };
}

export interface DtwWarpOptions {
  /** The clip's curves under a warp, to iterate until the warp settles; without it, one pass. */
  resynthesise?: Resynthesise;
  /** The step penalty as a fraction of the mean |measured| (default STEP_PENALTY). */
  penalty?: number;
  /** Hz, the warp's low-pass (default SMOOTH_HZ). */
  smoothHz?: number;
  /** s on the take's clock: the clip may not leave its first frame before this (the take is
   * still before its motion and the clip moves from its first frame). */
  earliestStartS?: number;
  /** s: ... nor reach its last frame after this (the take is still after its motion). */
  latestEndS?: number;
}

/**
 * The `dtw` warp's knots from curves on one clock: what the peak timeline calls for method
 * `dtw`.
 *
 * @param tS the common time base: a uniform grid on the take's clock, s (N rows, e.g. the
 *   take's frame times resampled at its frame rate).
 * @param measured the take's |a| − 1 (g) per paired sensor on that grid, lightly low-passed
 *   (6 Hz, as the peaks use): one array of N per sensor↔bone pair.
 * @param synthesised the clip's |d²x/dt² − g|/g − 1 at each paired bone's sensor point, in the
 *   same order, synthesised on the grid with the clip shown at `sourceT` (so on the take's
 *   clock, not the clip's own).
 * @param sourceT the current warp on the grid (N): the clip's source time shown at each row,
 *   non-decreasing, holding 0 before the matched span and `durationS` after it; e.g. the linear
 *   or smooth warp through the pairs, or the uniform stretch over the span.
 * @param durationS the clip's length, s (its last frame's source time).
 * @param pins the user's pinned pairs [take time, source time]: hard anchors the warp passes
 *   through exactly (each must lie within the band of the current warp).
 * @param bandS how far (s on the take's clock) the match may stray from the current warp
 *   (BANDS_S[0] = 0.6 s is the server's first pass).
 * @returns knots (takeT, sourceT), both strictly increasing, of a monotone warp from the take's
 *   clock to the clip's: piecewise linear between them (linearWarp), from where the clip leaves
 *   its first frame (takeT[0], source 0) to where it reaches its last; and the passes run.
 */
export function dtwWarpFromCurves(
  tS: ArrayLike<number>,
  measured: Curves,
  synthesised: Curves,
  sourceT: ArrayLike<number>,
  durationS: number,
  pins: readonly Anchor[],
  bandS: number,
  options: DtwWarpOptions = {},
): { takeT: Float64Array; sourceT: Float64Array; passes: number } {
  const penalty = options.penalty ?? STEP_PENALTY;
  const smoothHz = options.smoothHz ?? SMOOTH_HZ;
  const sortedPins = [...pins].sort((x, y) => x[0] - y[0] || x[1] - y[1]);
  const pinRows: Anchor[] = sortedPins.map(([pt, ps]) => [gridRow(tS, pt), ps]);
  const ends: EndRows = {};
  if (options.earliestStartS !== undefined)
    ends.earliestStart = gridRow(tS, options.earliestStartS);
  if (options.latestEndS !== undefined) ends.latestEnd = gridRow(tS, options.latestEndS);
  let dense: Float64Array;
  let passes: number;
  if (options.resynthesise === undefined) {
    const scale = meanAbs(measured) + 1e-9;
    const band = bandRows(tS, bandS);
    dense = dtwPass(
      tS,
      measured,
      synthesised,
      sourceT,
      durationS,
      pinRows,
      band,
      penalty * scale,
      smoothHz,
      ends,
    ).sourceT;
    passes = 1;
  } else {
    const bandsS = [bandS, ...BANDS_S.slice(1).map((b) => Math.min(b, bandS))];
    ({ sourceT: dense, passes } = settle(
      tS,
      measured,
      synthesised,
      sourceT,
      durationS,
      pinRows,
      options.resynthesise,
      { bandsS, penalty, smoothHz, ends },
    ));
  }
  const knots = warpKnots(tS, dense, durationS, sortedPins);
  return { takeT: knots.takeT, sourceT: knots.sourceT, passes };
}
