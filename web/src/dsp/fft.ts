/**
 * Discrete Fourier transforms for the analysis (which runs once and may allocate): a radix-2
 * complex FFT, and Bluestein's chirp-z form of it for any length, so the spectrum of a window of
 * any number of samples is the exact DFT numpy's rfft gives.
 */

/** In-place complex FFT; length a power of two. inverse: e^{+i...}, unscaled. */
export function fftInPlace(re: Float64Array, im: Float64Array, inverse: boolean): void {
  const n = re.length;
  if ((n & (n - 1)) !== 0) throw new Error(`FFT length ${n} is not a power of two`);
  for (let i = 1, j = 0; i < n; i++) {
    let bit = n >> 1;
    for (; j & bit; bit >>= 1) j ^= bit;
    j ^= bit;
    if (i < j) {
      const tr = re[i] as number;
      re[i] = re[j] as number;
      re[j] = tr;
      const ti = im[i] as number;
      im[i] = im[j] as number;
      im[j] = ti;
    }
  }
  const sign = inverse ? 1 : -1;
  for (let len = 2; len <= n; len <<= 1) {
    const half = len >> 1;
    // twiddles of this stage, computed directly (no accumulated rounding)
    const wr = new Float64Array(half);
    const wi = new Float64Array(half);
    for (let k = 0; k < half; k++) {
      const ang = (sign * 2 * Math.PI * k) / len;
      wr[k] = Math.cos(ang);
      wi[k] = Math.sin(ang);
    }
    for (let i = 0; i < n; i += len) {
      for (let k = 0; k < half; k++) {
        const a = i + k;
        const b = a + half;
        const cr = wr[k] as number;
        const ci = wi[k] as number;
        const br = re[b] as number;
        const bi = im[b] as number;
        const xr = br * cr - bi * ci;
        const xi = br * ci + bi * cr;
        const ar = re[a] as number;
        const ai = im[a] as number;
        re[b] = ar - xr;
        im[b] = ai - xi;
        re[a] = ar + xr;
        im[a] = ai + xi;
      }
    }
  }
}

/** |DFT| of the real signal x (length n) at bins 0 .. n/2 (numpy: np.abs(np.fft.rfft(x))). */
export function rfftMagnitude(x: Float64Array): Float64Array {
  const n = x.length;
  const bins = Math.floor(n / 2) + 1;
  const out = new Float64Array(bins);
  if (n === 0) return out;
  if ((n & (n - 1)) === 0) {
    const re = Float64Array.from(x);
    const im = new Float64Array(n);
    fftInPlace(re, im, false);
    for (let k = 0; k < bins; k++) out[k] = Math.hypot(re[k] as number, im[k] as number);
    return out;
  }
  // Bluestein: X_k = conj(w_k) sum_j (x_j conj(w_j)) w_{k-j}, w_j = e^{i pi j^2 / n}
  let size = 1;
  while (size < 2 * n - 1) size *= 2;
  const cr = new Float64Array(n);
  const ci = new Float64Array(n);
  for (let j = 0; j < n; j++) {
    // j^2 mod 2n keeps the angle small and exact
    const jj = (j * j) % (2 * n);
    const ang = (Math.PI * jj) / n;
    cr[j] = Math.cos(ang);
    ci[j] = Math.sin(ang);
  }
  const ar = new Float64Array(size);
  const ai = new Float64Array(size);
  for (let j = 0; j < n; j++) {
    ar[j] = (x[j] as number) * (cr[j] as number);
    ai[j] = -(x[j] as number) * (ci[j] as number);
  }
  const br = new Float64Array(size);
  const bi = new Float64Array(size);
  br[0] = cr[0] as number;
  bi[0] = ci[0] as number;
  for (let j = 1; j < n; j++) {
    br[j] = cr[j] as number;
    bi[j] = ci[j] as number;
    br[size - j] = cr[j] as number;
    bi[size - j] = ci[j] as number;
  }
  fftInPlace(ar, ai, false);
  fftInPlace(br, bi, false);
  for (let k = 0; k < size; k++) {
    const r = (ar[k] as number) * (br[k] as number) - (ai[k] as number) * (bi[k] as number);
    const i = (ar[k] as number) * (bi[k] as number) + (ai[k] as number) * (br[k] as number);
    ar[k] = r;
    ai[k] = i;
  }
  fftInPlace(ar, ai, true);
  for (let k = 0; k < bins; k++) {
    const yr = (ar[k] as number) / size;
    const yi = (ai[k] as number) / size;
    // times conj(w_k): the magnitude is |y_k|
    out[k] = Math.hypot(yr, yi);
  }
  return out;
}
