/**
 * Time warps for retiming: take time -> source (animation) time (DESIGN.md section 2 item 6).
 * Knots (take_t, source_t), both strictly increasing, the first and last the pinned ends;
 * outside them the warp holds the end:
 * - `linearWarp`: piecewise linear between the knots (the paper's redistribution of keys);
 * - `smoothWarp`: the monotone cubic through the knots (PCHIP: Fritsch–Carlson derivatives with
 *   scipy's PchipInterpolator end conditions), no jump in speed at a pair.
 *
 * Python twin: server/accmocap/mocap/warp.py (shared/vectors/mocap.warp).
 */

export type WarpMethod = 'linear' | 'smooth' | 'dtw';

/** Throws unless there are two or more knots, both coordinates strictly increasing. */
export function checkKnots(takeT: ArrayLike<number>, sourceT: ArrayLike<number>): void {
  if (takeT.length !== sourceT.length || takeT.length < 2) {
    throw new RangeError(
      'a warp needs at least two knots (its two ends), as many take as source times',
    );
  }
  for (let i = 1; i < takeT.length; i++) {
    if (!(
      (takeT[i] as number) > (takeT[i - 1] as number) &&
      (sourceT[i] as number) > (sourceT[i - 1] as number)
    )) {
      throw new RangeError(
        "the warp's pairs cross or coincide: take and source times must both increase",
      );
    }
  }
}

/** The knot interval holding t (clamped to the knots), numpy.interp's choice at a knot. */
function interval(takeT: ArrayLike<number>, t: number): number {
  let lo = 0;
  let hi = takeT.length - 1;
  while (hi - lo > 1) {
    const mid = (lo + hi) >> 1;
    if ((takeT[mid] as number) <= t) lo = mid;
    else hi = mid;
  }
  return lo;
}

/** Source time at take time t: piecewise linear, ends held. */
export function linearWarp(
  takeT: ArrayLike<number>,
  sourceT: ArrayLike<number>,
  t: number,
): number {
  const n = takeT.length;
  if (t <= (takeT[0] as number)) return sourceT[0] as number;
  if (t >= (takeT[n - 1] as number)) return sourceT[n - 1] as number;
  const k = interval(takeT, t);
  const t0 = takeT[k] as number;
  const s0 = sourceT[k] as number;
  const slope = ((sourceT[k + 1] as number) - s0) / ((takeT[k + 1] as number) - t0);
  return slope * (t - t0) + s0;
}

function sign(x: number): number {
  return x > 0 ? 1 : x < 0 ? -1 : 0;
}

/** scipy's PCHIP end derivative (Moler, pchiptx): three-point estimate, shape preserving. */
function edgeDerivative(h0: number, h1: number, m0: number, m1: number): number {
  const d = ((2 * h0 + h1) * m0 - h0 * m1) / (h0 + h1);
  if (sign(d) !== sign(m0)) return 0;
  if (sign(m0) !== sign(m1) && Math.abs(d) > 3 * Math.abs(m0)) return 3 * m0;
  return d;
}

/** PCHIP derivatives at the knots (scipy.interpolate.PchipInterpolator._find_derivatives). */
export function pchipDerivatives(x: ArrayLike<number>, y: ArrayLike<number>): Float64Array {
  const n = x.length;
  const h = new Float64Array(n - 1);
  const m = new Float64Array(n - 1);
  for (let k = 0; k < n - 1; k++) {
    h[k] = (x[k + 1] as number) - (x[k] as number);
    m[k] = ((y[k + 1] as number) - (y[k] as number)) / (h[k] as number);
  }
  const d = new Float64Array(n);
  if (n === 2) {
    d[0] = m[0] as number;
    d[1] = m[0] as number;
    return d;
  }
  for (let k = 1; k < n - 1; k++) {
    const mk = m[k] as number;
    const mp = m[k - 1] as number;
    if (sign(mk) !== sign(mp) || mk === 0 || mp === 0) {
      d[k] = 0;
    } else {
      const w1 = 2 * (h[k] as number) + (h[k - 1] as number);
      const w2 = (h[k] as number) + 2 * (h[k - 1] as number);
      d[k] = 1 / ((w1 / mp + w2 / mk) / (w1 + w2));
    }
  }
  d[0] = edgeDerivative(h[0] as number, h[1] as number, m[0] as number, m[1] as number);
  d[n - 1] = edgeDerivative(
    h[n - 2] as number,
    h[n - 3] as number,
    m[n - 2] as number,
    m[n - 3] as number,
  );
  return d;
}

/** A monotone cubic through knots: evaluate with `at(t)` (ends held). */
export class SmoothWarp {
  private readonly x: Float64Array;
  private readonly y: Float64Array;
  private readonly d: Float64Array;

  constructor(takeT: ArrayLike<number>, sourceT: ArrayLike<number>) {
    checkKnots(takeT, sourceT);
    this.x = Float64Array.from(takeT);
    this.y = Float64Array.from(sourceT);
    this.d = pchipDerivatives(this.x, this.y);
  }

  at(t: number): number {
    const n = this.x.length;
    const tc = Math.min(Math.max(t, this.x[0] as number), this.x[n - 1] as number);
    const k = Math.min(interval(this.x, tc), n - 2);
    const x0 = this.x[k] as number;
    const h = (this.x[k + 1] as number) - x0;
    const y0 = this.y[k] as number;
    const y1 = this.y[k + 1] as number;
    const d0 = this.d[k] as number;
    const d1 = this.d[k + 1] as number;
    // the cubic Hermite segment in scipy's PPoly form: c3 u³ + c2 u² + c1 u + c0, u = t − x0
    const slope = (y1 - y0) / h;
    const c3 = (d0 + d1 - 2 * slope) / (h * h);
    const c2 = (3 * slope - 2 * d0 - d1) / h;
    const u = tc - x0;
    return ((c3 * u + c2) * u + d0) * u + y0;
  }
}

export function smoothWarp(
  takeT: ArrayLike<number>,
  sourceT: ArrayLike<number>,
  t: number,
): number {
  return new SmoothWarp(takeT, sourceT).at(t);
}

/**
 * Knots (the span's two ends and the pairs between) whose two end pieces, from an end to the
 * nearest pair, follow a dense warp's shape instead (the dtw warp that found the span and
 * placed the pairs): no pair says how the take gets from its span's end to its first (last)
 * pair, and a straight line there is the uniform stretch's mistake where a performer eases in
 * from rest (or out to it). Between the pairs the knots are kept. An end piece is the dense
 * warp's knots strictly between the end and the pair, their source times scaled about the end
 * (s0 + (d − s0)(s1 − s0)/(d(t1) − s0), d(t1) the dense warp at the pair) so the piece meets the
 * pair without a kink of its own. With no pair between the ends, or a dense warp that has not
 * left the end by the pair, that end as it is. Twin of warp.py `through_ends`.
 */
export function throughEnds(
  takeT: ArrayLike<number>,
  sourceT: ArrayLike<number>,
  denseT: ArrayLike<number>,
  denseS: ArrayLike<number>,
): { takeT: number[]; sourceT: number[] } {
  checkKnots(takeT, sourceT);
  const n = takeT.length;
  const kt = Array.from(takeT);
  const ks = Array.from(sourceT);
  if (n < 3) return { takeT: kt, sourceT: ks };
  checkKnots(denseT, denseS);
  const t0 = kt[0] as number;
  const s0 = ks[0] as number;
  const t1 = kt[1] as number;
  const s1 = ks[1] as number;
  const tb = kt[n - 2] as number;
  const sb = ks[n - 2] as number;
  const te = kt[n - 1] as number;
  const se = ks[n - 1] as number;
  const outT: number[] = [t0];
  const outS: number[] = [s0];
  const d1 = linearWarp(denseT, denseS, t1);
  if (d1 > s0) {
    const scale = (s1 - s0) / (d1 - s0);
    for (let i = 0; i < denseT.length; i++) {
      const t = denseT[i] as number;
      if (t > t0 && t < t1) {
        outT.push(t);
        outS.push(s0 + ((denseS[i] as number) - s0) * scale);
      }
    }
  }
  for (let k = 1; k < n - 1; k++) {
    outT.push(kt[k] as number);
    outS.push(ks[k] as number);
  }
  const db = linearWarp(denseT, denseS, tb);
  if (db < se) {
    const scale = (se - sb) / (se - db);
    for (let i = 0; i < denseT.length; i++) {
      const t = denseT[i] as number;
      if (t > tb && t < te) {
        outT.push(t);
        outS.push(se - (se - (denseS[i] as number)) * scale);
      }
    }
  }
  outT.push(te);
  outS.push(se);
  const keptT: number[] = [outT[0] as number];
  const keptS: number[] = [outS[0] as number];
  for (let i = 1; i < outT.length; i++) {
    // each knot after the last one kept on both clocks (the guard of an odd warp)
    if (
      (outT[i] as number) > (keptT[keptT.length - 1] as number) &&
      (outS[i] as number) > (keptS[keptS.length - 1] as number)
    ) {
      keptT.push(outT[i] as number);
      keptS.push(outS[i] as number);
    }
  }
  return { takeT: keptT, sourceT: keptS };
}
