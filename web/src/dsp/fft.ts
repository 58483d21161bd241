/**
 * Discrete Fourier transforms for the analysis (which runs once and may allocate): a radix-2
 * complex FFT, and Bluestein's chirp-z form of it for any length, so the spectrum of a window of
 * any number of samples is the exact DFT numpy's rfft gives.
 */

const twiddles = new Map<number, { cos: Float64Array; sin: Float64Array }>();

/** cos and sin of 2 pi k / n for k < n / 2, once per size. */
function twiddleTable(n: number): { cos: Float64Array; sin: Float64Array } {
  let t = twiddles.get(n);
  if (!t) {
    const cos = new Float64Array(n / 2);
    const sin = new Float64Array(n / 2);
    for (let k = 0; k < n / 2; k++) {
      cos[k] = Math.cos((2 * Math.PI * k) / n);
      sin[k] = Math.sin((2 * Math.PI * k) / n);
    }
    t = { cos, sin };
    twiddles.set(n, t);
  }
  return t;
}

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
  if (n < 2) return;
  const { cos, sin } = twiddleTable(n);
  const sign = inverse ? 1 : -1;
  for (let len = 2; len <= n; len <<= 1) {
    const half = len >> 1;
    const stride = n / len;
    for (let i = 0; i < n; i += len) {
      for (let k = 0; k < half; k++) {
        const a = i + k;
        const b = a + half;
        const cr = cos[k * stride] as number;
        const ci = sign * (sin[k * stride] as number);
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

/** The DFT of the complex signal (re, im) of any length into (outRe, outIm): radix-2 when the
 * length is a power of two, else Bluestein's chirp-z form. */
export function dft(
  re: Float64Array,
  im: Float64Array,
  outRe: Float64Array,
  outIm: Float64Array,
): void {
  const n = re.length;
  if ((n & (n - 1)) === 0) {
    outRe.set(re);
    outIm.set(im);
    fftInPlace(outRe, outIm, false);
    return;
  }
  // X_k = conj(w_k) sum_j (x_j conj(w_j)) w_{k-j}, w_j = e^{i pi j^2 / n}
  let size = 1;
  while (size < 2 * n - 1) size *= 2;
  const cr = new Float64Array(n);
  const ci = new Float64Array(n);
  for (let j = 0; j < n; j++) {
    const jj = (j * j) % (2 * n); // keeps the angle small and exact
    const ang = (Math.PI * jj) / n;
    cr[j] = Math.cos(ang);
    ci[j] = Math.sin(ang);
  }
  const ar = new Float64Array(size);
  const ai = new Float64Array(size);
  for (let j = 0; j < n; j++) {
    const xr = re[j] as number;
    const xi = im[j] as number;
    const wr = cr[j] as number;
    const wi = ci[j] as number;
    ar[j] = xr * wr + xi * wi;
    ai[j] = xi * wr - xr * wi;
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
  for (let k = 0; k < n; k++) {
    const yr = (ar[k] as number) / size;
    const yi = (ai[k] as number) / size;
    const wr = cr[k] as number;
    const wi = ci[k] as number;
    outRe[k] = yr * wr + yi * wi;
    outIm[k] = yi * wr - yr * wi;
  }
}

/** |rfft| of two real signals of one length at once (one complex DFT of a + i b), bins 0..n/2. */
export function rfftMagnitudes2(a: Float64Array, b: Float64Array): [Float64Array, Float64Array] {
  const n = a.length;
  const zr = new Float64Array(n);
  const zi = new Float64Array(n);
  dft(a, b, zr, zi);
  const bins = Math.floor(n / 2) + 1;
  const ma = new Float64Array(bins);
  const mb = new Float64Array(bins);
  for (let k = 0; k < bins; k++) {
    const m = (n - k) % n;
    const pr = zr[k] as number;
    const pi = zi[k] as number;
    const qr = zr[m] as number;
    const qi = -(zi[m] as number); // conj(Z[n - k])
    // A_k = (Z_k + conj Z_{n-k}) / 2, B_k = (Z_k - conj Z_{n-k}) / 2i
    ma[k] = Math.hypot((pr + qr) / 2, (pi + qi) / 2);
    mb[k] = Math.hypot((pi - qi) / 2, (pr - qr) / 2);
  }
  return [ma, mb];
}
