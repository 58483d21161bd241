/**
 * Where the clip plays on the take, and the best of several dtw starts (DESIGN.md section 5):
 * the part of `accmocap retime`'s dtw that comes before and around dtwPolish.ts, so the page
 * makes the same choices.
 *
 * - `findSpans`: the uniform stretches [start, end] that map the clip onto the part of the take
 *   it was acted in, by pattern searches from several guesses (the curves' active parts),
 *   judged on activity envelopes;
 * - `stillEnds`: where the take is still before (after) its motion and the clip moves at its
 *   start (end), the clip may not play there;
 * - `planStarts`: both, the spans widened to hold the pins and the take's motion as one more;
 * - `bestOfStarts`: polishedDtwWarp from the stretch over each span (the first also from the
 *   warp through the pairs), the warp that matches best kept.
 *
 * The clip's own activity comes in as `clipCurves` (P channels of M keys at keyHz): its specific
 * force − 1 at the paired points on its own clock. Python twin:
 * server/accmocap/mocap/dtw_span.py (shared/vectors/mocap.dtw_span).
 */
import { gridRow, warpKnots, type Anchor, type Curves } from './dtw';
import {
  easedIntegral,
  envelope,
  interp,
  LONG_TAKE_S,
  polishedDtwWarp,
  softClip,
  warpCost,
  type WarpProblem,
} from './dtwPolish';
import { frameRateHz, lowpassZeroPhase } from './smoothing';
import { linearWarp, SmoothWarp } from './warp';

/** Of the envelope's 95th percentile: where a curve is active. */
export const ACTIVE_FRACTION = 0.15;
/** stillEnds: of the 95th percentile of |a| − 1, a take still there. */
export const STILL_FRACTION = 0.005;
/** s: ... and beside its motion. */
export const END_MARGIN_S = 0.0;
/** s: the clip "moves at its start (end)" when it does within this. */
export const CLIP_EDGE_S = 0.1;
/** Spans tried (and the take's motion), the best kept. */
export const DTW_STARTS = 3;
/** s: the shortest stretch tried. */
export const MIN_SPAN_S = 0.2;
/** s: spans closer than this (start and end summed) are one. */
export const DISTINCT_S = 0.1;
/** Hz, the envelope of a curve's activity (dtw_polish.ACTIVE_HZ). */
const ACTIVE_HZ = 1.0;

export type Span = readonly [number, number];

const at = (x: ArrayLike<number>, i: number): number => x[i] as number;

/** numpy.percentile (linear interpolation between the order statistics). */
export function percentile(x: ArrayLike<number>, q: number): number {
  const s = Float64Array.from(x).sort();
  const pos = (q / 100) * (s.length - 1);
  const lo = Math.floor(pos);
  const hi = Math.min(lo + 1, s.length - 1);
  return at(s, lo) + (pos - lo) * (at(s, hi) - at(s, lo));
}

/** Sum over channels, per row. */
function sumRows(x: Curves): Float64Array {
  const n = (x[0] as ArrayLike<number>).length;
  const out = new Float64Array(n);
  for (const ch of x) for (let i = 0; i < n; i++) out[i] = (out[i] as number) + at(ch, i);
  return out;
}

/** The first and last time the activity envelope of x is above ACTIVE_FRACTION of its 95th
 * percentile (all of t where it never is). */
export function activeSpan(x: ArrayLike<number>, t: ArrayLike<number>, rateHz: number): Span {
  const env = Float64Array.from(x, Math.abs);
  lowpassZeroPhase(env, Math.min(ACTIVE_HZ, 0.45 * rateHz), rateHz);
  const level = ACTIVE_FRACTION * percentile(env, 95);
  let first = -1;
  let last = -1;
  for (let i = 0; i < env.length; i++) {
    if ((env[i] as number) > level) {
      if (first < 0) first = i;
      last = i;
    }
  }
  if (first < 0) return [at(t, 0), at(t, t.length - 1)];
  return [at(t, first), at(t, last)];
}

/** The uniform stretch of the clip over [startS, endS] (not clamped: resynthesis holds). */
export function uniform(prob: WarpProblem, startS: number, endS: number): Float64Array {
  const rate = prob.durationS / (endS - startS);
  const out = new Float64Array(prob.t.length);
  for (let i = 0; i < out.length; i++) out[i] = (at(prob.t, i) - startS) * rate;
  return out;
}

/** How well the activity envelopes agree (mean |difference|). */
export function spanCost(prob: WarpProblem, envM: Curves, sourceT: Float64Array): number {
  const envC = envelope(prob, prob.synthesise(sourceT));
  let sum = 0;
  let count = 0;
  envM.forEach((m, j) => {
    const c = envC[j] as ArrayLike<number>;
    for (let i = 0; i < m.length; i++) sum += Math.abs(at(m, i) - at(c, i));
    count += m.length;
  });
  return sum / count;
}

/** [cost, start, end] of the best uniform stretch near [start, end], steps halving. `costs`
 * (span costs by "start end", shared by the searches of one findSpans) saves resynthesising a
 * stretch already judged: the searches from several guesses meet and walk the same points. */
export function patternSearch(
  prob: WarpProblem,
  envM: Curves,
  start0: number,
  end0: number,
  costs: Map<string, number> = new Map(),
): [number, number, number] {
  const costOf = (a: number, b: number): number => {
    const key = `${a} ${b}`;
    let c = costs.get(key);
    if (c === undefined) {
      c = spanCost(prob, envM, uniform(prob, a, b));
      costs.set(key, c);
    }
    return c;
  };
  let start = start0;
  let end = end0;
  let best = costOf(start, end);
  let step = Math.max(0.1 * (end - start), 0.05);
  const moves: readonly (readonly [number, number])[] = [
    [-1, 0],
    [1, 0],
    [0, -1],
    [0, 1],
    [-1, -1],
    [1, 1],
    [-1, 1],
    [1, -1],
  ];
  while (step > (prob.long ? 0.02 : 0.004)) {
    let moved = false;
    for (const [ds, de] of moves) {
      const s2 = start + ds * step;
      const e2 = end + de * step;
      if (e2 - s2 < MIN_SPAN_S) continue;
      const c = costOf(s2, e2);
      if (c < best) {
        best = c;
        start = s2;
        end = e2;
        moved = true;
        break;
      }
    }
    if (!moved) step /= 2;
  }
  return [best, start, end];
}

/** The spans [start, end] on the take's clock of the uniform stretches that best fit the take,
 * from several first guesses, best first. */
export function findSpans(prob: WarpProblem, clipCurves: Curves, keyHz: number): Span[] {
  const S = prob.durationS;
  const acc = sumRows(clipCurves);
  const keyT = Float64Array.from(acc, (_, i) => i / keyHz);
  const [sa0, sa1] = activeSpan(acc, keyT, keyHz);
  const [ta0, ta1] = activeSpan(sumRows(prob.measured), prob.t, prob.rateHz);
  const first = at(prob.t, 0);
  const last = at(prob.t, prob.t.length - 1);
  let guesses: Span[] = [
    [first, last],
    [ta0, ta1],
    [first, ta1],
    [ta0, last],
  ];
  if (prob.long) guesses = guesses.slice(0, 1);
  if (sa1 - sa0 > 0.1 * S && ta1 > ta0) {
    const rate = (sa1 - sa0) / (ta1 - ta0); // source s per take s
    guesses.unshift([ta0 - sa0 / rate, ta1 + (S - sa1) / rate]);
    if (prob.long) guesses = guesses.slice(0, 1);
  }
  const long = guesses.filter(([a, b]) => b - a >= MIN_SPAN_S);
  if (prob.long) {
    const out = long.map(([a, b]): Span => [Math.max(a, first), Math.min(b, last)]);
    return out.length ? out : [[first, last]];
  }
  const envM = envelope(prob, prob.measured);
  const costs = new Map<string, number>();
  const found = long.map(([a, b]) => patternSearch(prob, envM, a, b, costs));
  // Python sorts the (cost, start, end) tuples
  found.sort((x, y) => x[0] - y[0] || x[1] - y[1] || x[2] - y[2]);
  if (!found.length) return [[first, last]];
  const spans: Span[] = [];
  for (const [, a, b] of found) {
    if (spans.every(([a2, b2]) => Math.abs(a - a2) + Math.abs(b - b2) > DISTINCT_S)) {
      spans.push([Math.max(a, first), Math.min(b, last)]);
    }
  }
  return spans;
}

/** The first and last row where the take moves: |a| − 1 (summed over the pairs) above
 * STILL_FRACTION of its 95th percentile; null where it never does. */
export function movingRows(measured: Curves): [number, number] | null {
  const x = sumRows(measured).map(Math.abs);
  const level = STILL_FRACTION * percentile(x, 95);
  let first = -1;
  let last = -1;
  for (let i = 0; i < x.length; i++) {
    if ((x[i] as number) > level) {
      if (first < 0) first = i;
      last = i;
    }
  }
  return first < 0 ? null : [first, last];
}

/** The earliest row the warp may leave the clip's first frame and the latest it may reach its
 * last: where the take is still before (after) its motion and the clip moves at its start
 * (end), END_MARGIN_S beside the motion; undefined where a side has no such stillness. */
export function stillEnds(
  prob: WarpProblem,
  clipCurves: Curves,
  keyHz: number,
): { earliestStart?: number; latestEnd?: number } {
  const n = prob.t.length;
  const moves = movingRows(prob.measured);
  if (moves === null) return {};
  const m = (clipCurves[0] as ArrayLike<number>).length;
  const acc = new Float64Array(m);
  for (const ch of clipCurves)
    for (let i = 0; i < m; i++) acc[i] = (acc[i] as number) + Math.abs(at(ch, i));
  const edge = Math.max(1, Math.round(CLIP_EDGE_S * keyHz));
  const moving = STILL_FRACTION * percentile(acc, 95);
  const margin = Math.round(END_MARGIN_S * prob.rateHz);
  const lo = moves[0] - margin;
  const hi = moves[1] + margin;
  const maxOf = (from: number, to: number): number => {
    let v = -Infinity;
    for (let i = Math.max(0, from); i < Math.min(m, to); i++) v = Math.max(v, acc[i] as number);
    return v;
  };
  const out: { earliestStart?: number; latestEnd?: number } = {};
  if (lo > 0 && maxOf(0, edge) > moving) out.earliestStart = lo;
  if (hi < n - 1 && maxOf(m - edge, m) > moving) out.latestEnd = hi;
  return out;
}

/** The spans to start dtw from (findSpans, each widened to hold the pins, and the take's
 * motion as one more) and the end rows (stillEnds; a pin overrides: the clip plays where a pin
 * says it does). */
export function planStarts(
  prob: WarpProblem,
  clipCurves: Curves,
  keyHz: number,
  pins: readonly Anchor[],
  pinGapS = 0.1,
): { spans: Span[]; ends: { earliestStart?: number; latestEnd?: number } } {
  const sorted = [...pins].sort((x, y) => x[0] - y[0] || x[1] - y[1]);
  let spans = findSpans(prob, clipCurves, keyHz);
  if (sorted.length) {
    const first = (sorted[0] as Anchor)[0] - pinGapS;
    const last = (sorted[sorted.length - 1] as Anchor)[0] + pinGapS;
    spans = spans.map(([a, b]): Span => [Math.min(a, first), Math.max(b, last)]);
  }
  const ends = stillEnds(prob, clipCurves, keyHz);
  if (sorted.length) {
    const rows = sorted.map(([t]) => gridRow(prob.t, t));
    if (ends.earliestStart !== undefined) {
      ends.earliestStart = Math.min(ends.earliestStart, Math.min(...rows) - 1);
    }
    if (ends.latestEnd !== undefined) {
      ends.latestEnd = Math.max(ends.latestEnd, Math.max(...rows) + 1);
    }
  }
  const moves = movingRows(prob.measured);
  if (moves !== null && !prob.long) {
    const a = at(prob.t, moves[0]);
    const b = at(prob.t, moves[1]);
    if (
      b - a >= MIN_SPAN_S &&
      spans.every(([a2, b2]) => Math.abs(a - a2) + Math.abs(b - b2) > DISTINCT_S)
    ) {
      spans = [...spans.slice(0, DTW_STARTS), [a, b]];
    }
  }
  return { spans, ends };
}

/** The stretch of the clip over [a, b] on the grid, through the pins inside (the monotone
 * cubic through them; linear without). */
function stretch(prob: WarpProblem, a: number, b: number, pins: readonly Anchor[]): Float64Array {
  const inside = pins.filter(([t]) => a < t && t < b);
  const kt = [a, ...inside.map(([t]) => t), b];
  const ks = [0, ...inside.map(([, s]) => s), prob.durationS];
  if (pins.length) {
    const w = new SmoothWarp(kt, ks);
    return Float64Array.from(prob.t, (t) => w.at(t));
  }
  return Float64Array.from(prob.t, (t) => linearWarp(kt, ks, t));
}

/** s: the eases tried at the ends of the first span (easedStretch). */
export const EASES_S: readonly number[] = [1.0];

/** The stretch of the clip over [a, b] with each end where the clip moves (`prob.eases`) eased
 * from (to) rest over easeS (easedIntegral: the speed rises from 0 over easeS centred on a, and
 * falls so around b), the straight part unchanged. Not clamped. */
export function easedStretch(prob: WarpProblem, a: number, b: number, easeS: number): Float64Array {
  const S = prob.durationS;
  const v = S / (b - a);
  const w = Math.min(easeS, b - a);
  const [easeIn, easeOut] = prob.eases ?? [false, false];
  return Float64Array.from(prob.t, (t) => {
    if (t < 0.5 * (a + b))
      return easeIn ? v * w * easedIntegral((t - (a - 0.5 * w)) / w) : v * (t - a);
    const d = prob.restBeyondS ?? 0;
    return easeOut
      ? Math.min(S + d - v * w * easedIntegral((b + 0.5 * w + d / v - t) / w), S)
      : v * (t - a);
  });
}

/** The dtw warp's knots, its DTW passes and the span it started from: polishedDtwWarp from the
 * stretch over each of the first DTW_STARTS + 1 spans (one for a long take), the first also
 * from `throughPairs` (a warp through the proposed pairs) where that matches better; the warp
 * that matches best kept. */
export function bestOfStarts(
  prob: WarpProblem,
  spans: readonly Span[],
  pins: readonly Anchor[],
  throughPairs: Float64Array | null = null,
): { takeT: Float64Array; sourceT: Float64Array; passes: number; span: Span } {
  const sorted = [...pins].sort((x, y) => x[0] - y[0] || x[1] - y[1]);
  const pinRows: Anchor[] = sorted.map(([t, s]) => [gridRow(prob.t, t), s]);
  let best: {
    cost: number;
    takeT: Float64Array;
    sourceT: Float64Array;
    passes: number;
    span: Span;
  } | null = null;
  const starts: [Span, Float64Array | null][] = spans
    .slice(0, prob.long ? 1 : DTW_STARTS + 1)
    .map((span) => [span, null]);
  const [ea, eb] = (spans[0] ?? [0, 0]) as Span;
  if (!sorted.length && !prob.long && spans.length && (prob.eases ?? []).some((e) => e)) {
    for (const w of EASES_S)
      if (eb - ea > 2 * w) starts.push([[ea, eb], easedStretch(prob, ea, eb, w)]);
  }
  const tried: Float64Array[] = []; // the starts polished so far
  starts.forEach(([[a, b], given], k) => {
    let initial = given ?? stretch(prob, a, b, sorted);
    if (
      k === 0 &&
      throughPairs !== null &&
      warpCost(prob, throughPairs) < warpCost(prob, initial)
    ) {
      initial = throughPairs;
    }
    // spans distinct before they were clipped to the take can be one after: the same start
    // polishes to the same warp at the same cost, which would not be kept (not cheaper)
    if (tried.some((w) => sameArray(w, initial))) return;
    tried.push(initial);
    const { sourceT: dense, passes } = polishedDtwWarp(prob, initial, pinRows);
    const knots = warpKnots(prob.t, dense, prob.durationS, sorted);
    const cost = warpCost(
      prob,
      Float64Array.from(prob.t, (t) => interp(t, knots.takeT, knots.sourceT)),
    );
    if (best === null || cost < best.cost) {
      best = { cost, takeT: knots.takeT, sourceT: knots.sourceT, passes, span: [a, b] };
    }
  });
  if (best === null) throw new RangeError('dtw needs at least one span to start from');
  const { takeT, sourceT, passes, span } = best;
  return { takeT, sourceT, passes, span };
}

function sameArray(x: ArrayLike<number>, y: ArrayLike<number>): boolean {
  if (x.length !== y.length) return false;
  for (let i = 0; i < x.length; i++) if (x[i] !== y[i]) return false;
  return true;
}

/** dtwFromCurves keeps this many resynthesised warps for a second ask. */
const RECENT_WARPS = 8;

export interface DtwFromCurvesOptions {
  /** Hears the pace (clip s per take s) of the best span before the passes: the page low-passes
   * the clip's points on its own clock at it, as the command line does. */
  onPace?: (pace: number) => void;
  /** The warp on the grid through pairs proposed on the spans (the first the best), or null. */
  throughPairs?: (spans: readonly Span[]) => Float64Array | null;
  /** Whether the clip moves at its first and at its last key (accmocap.retime.moving_ends):
   * those ends may be eased from (to) rest. */
  eases?: readonly [boolean, boolean];
  /** s of the clip: an eased end comes to rest this far past the last key (half a key: the
   * motion the clip was cut from ends somewhere in the key after its last). */
  restBeyondS?: number;
}

/**
 * The whole dtw of `accmocap retime` from curves: what the peak timeline runs for method `dtw`.
 *
 * @param tS a uniform grid over the take, s (N rows).
 * @param measured the take's |a| − 1 (g) per paired sensor on it, low-passed; soft-clipped here.
 * @param durationS the clip's length, s.
 * @param pins the user's pinned pairs [take time, source time]: hard anchors.
 * @param resynthesise source times (N) -> the clip's curves on the grid shown at them, in the
 *   order of `measured`; soft-clipped here. A function of the source times alone (what it shows
 *   may change only in `onPace`): a warp asked for again is answered from the last few.
 * @param clipCurves the clip's specific force − 1 per pair on its own clock (M keys at keyHz).
 * @returns knots (takeT, sourceT) of the warp, piecewise linear, from where the clip leaves its
 *   first frame to where it reaches its last; the DTW passes, the spans tried, the end rows and
 *   the span the kept warp started from.
 */
export function dtwFromCurves(
  tS: ArrayLike<number>,
  measured: Curves,
  durationS: number,
  pins: readonly Anchor[],
  resynthesise: (sourceT: Float64Array) => Curves,
  clipCurves: Curves,
  keyHz: number,
  options: DtwFromCurvesOptions = {},
): {
  takeT: Float64Array;
  sourceT: Float64Array;
  passes: number;
  spans: Span[];
  ends: { earliestStart?: number; latestEnd?: number };
  span: Span;
} {
  const n = tS.length;
  // the last few resynthesised warps and their curves (read, never changed, by their callers):
  // a polish step that moves nothing, the cost of the warp a pass kept, ... ask again for one
  const recent: { sourceT: Float64Array; curves: Curves }[] = [];
  const prob: WarpProblem = {
    t: tS,
    measured: measured.map(softClip),
    synthesise: (s) => {
      const hit = recent.find((r) => sameArray(r.sourceT, s));
      if (hit) return hit.curves;
      const curves = resynthesise(s).map(softClip);
      recent.unshift({ sourceT: Float64Array.from(s), curves });
      if (recent.length > RECENT_WARPS) recent.pop();
      return curves;
    },
    durationS,
    long: at(tS, n - 1) - at(tS, 0) > LONG_TAKE_S,
    rateHz: frameRateHz(tS),
  };
  if (options.eases !== undefined) prob.eases = options.eases;
  if (options.restBeyondS !== undefined) prob.restBeyondS = options.restBeyondS;
  const { spans, ends } = planStarts(prob, clipCurves, keyHz, pins);
  const [a, b] = spans[0] as Span;
  options.onPace?.(durationS / (b - a));
  recent.length = 0; // what the clip shows may change with the pace
  if (ends.earliestStart !== undefined) prob.earliestStart = ends.earliestStart;
  if (ends.latestEnd !== undefined) prob.latestEnd = ends.latestEnd;
  const guide = options.throughPairs ? options.throughPairs(spans) : null;
  const r = bestOfStarts(prob, spans, pins, guide);
  return { ...r, spans, ends };
}
