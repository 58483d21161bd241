/**
 * The few statistics the decoder shares with its Python twin, computed the way numpy computes
 * them (np.median, np.percentile's linear method, np.interp), so both sides pick the same
 * numbers. They allocate nothing but what the caller passes: the analysis calls them once, the
 * streaming path only on small scratch arrays.
 */

/** Median of the first `n` values of `values`, sorting them in place (numpy: mean of the two
 * middle values when n is even). NaN for n = 0. */
export function medianInPlace(values: Float64Array, n: number = values.length): number {
  if (n <= 0) return NaN;
  const v = n === values.length ? values : values.subarray(0, n);
  v.sort();
  const h = n >> 1;
  return n % 2 === 1 ? (v[h] as number) : ((v[h - 1] as number) + (v[h] as number)) / 2;
}

/** Median of a small list (at most a few dozen values), sorted in `scratch` by insertion. */
export function smallMedian(values: Float64Array, n: number, scratch: Float64Array): number {
  if (n <= 0) return NaN;
  for (let i = 0; i < n; i++) {
    const x = values[i] as number;
    let j = i - 1;
    while (j >= 0 && (scratch[j] as number) > x) {
      scratch[j + 1] = scratch[j] as number;
      j--;
    }
    scratch[j + 1] = x;
  }
  const h = n >> 1;
  return n % 2 === 1
    ? (scratch[h] as number)
    : ((scratch[h - 1] as number) + (scratch[h] as number)) / 2;
}

/** numpy's percentile (linear interpolation) of already sorted values, q in 0..100. */
export function percentileSorted(sorted: Float64Array, q: number): number {
  const n = sorted.length;
  if (n === 0) return NaN;
  const virtual = (q / 100) * (n - 1);
  const lo = Math.floor(virtual);
  const hi = Math.min(lo + 1, n - 1);
  const t = virtual - lo;
  const a = sorted[lo] as number;
  const b = sorted[hi] as number;
  const diff = b - a;
  // numpy's _lerp: from whichever end is nearer
  return t >= 0.5 ? b - diff * (1 - t) : a + diff * t;
}

/** np.interp(x, xp, fp) for increasing xp (first `n` entries), with numpy's end values. */
export function interp(
  x: number,
  xp: Float64Array,
  fp: Float64Array,
  n: number = xp.length,
  left: number = fp[0] as number,
  right: number = fp[n - 1] as number,
): number {
  if (n === 0) return NaN;
  if (x < (xp[0] as number)) return left;
  if (x > (xp[n - 1] as number)) return right;
  if (x === xp[n - 1]) return fp[n - 1] as number;
  // binary search: xp[j] <= x < xp[j + 1]
  let lo = 0;
  let hi = n - 1;
  while (hi - lo > 1) {
    const mid = (lo + hi) >> 1;
    if ((xp[mid] as number) <= x) lo = mid;
    else hi = mid;
  }
  const x0 = xp[lo] as number;
  const y0 = fp[lo] as number;
  const slope = ((fp[lo + 1] as number) - y0) / ((xp[lo + 1] as number) - x0);
  const y = slope * (x - x0) + y0;
  return Number.isNaN(y) ? y0 : y;
}

/** np.round: to the nearest integer, ties to even. */
export function roundHalfEven(x: number): number {
  const r = Math.round(x);
  return r - x === 0.5 && r % 2 !== 0 ? r - 1 : r;
}
