/**
 * Smoothing of gravity readings (DESIGN.md section 2, item 5): one second-order Butterworth
 * section (bilinear, prewarped) in direct form II transposed, started in its steady state on the
 * first frame. `lowpassCausal` (live: forward only; `LowpassLive` per sample) and
 * `lowpassZeroPhase` (recordings: forward, then backward from the last frame: no delay).
 *
 * Python twin: server/accmocap/mocap/smoothing.py (shared/vectors/mocap.lowpass).
 */

export const DEFAULT_CUTOFF_HZ = 6; // Hz

export interface Biquad {
  b0: number;
  b1: number;
  b2: number;
  a1: number;
  a2: number;
}

export function butter2(cutoffHz: number, frameHz: number): Biquad {
  if (!(cutoffHz > 0 && cutoffHz < 0.5 * frameHz)) {
    throw new RangeError(
      `a low-pass at ${cutoffHz} Hz needs a frame rate above ${2 * cutoffHz} Hz (frames come at ${frameHz} Hz)`,
    );
  }
  const k = Math.tan((Math.PI * cutoffHz) / frameHz);
  const q = Math.SQRT2;
  const norm = 1 / (1 + q * k + k * k);
  const b0 = k * k * norm;
  return { b0, b1: 2 * b0, b2: b0, a1: 2 * (k * k - 1) * norm, a2: (1 - q * k + k * k) * norm };
}

/** One pass over x[offset + i·stride], i = 0..n−1, in place; forward or backward. */
function pass(
  f: Biquad,
  x: Float64Array,
  n: number,
  offset: number,
  stride: number,
  backward: boolean,
): void {
  if (n === 0) return;
  const { b0, b1, b2, a1, a2 } = f;
  const first = backward ? offset + (n - 1) * stride : offset;
  const step = backward ? -stride : stride;
  const x0 = x[first] as number;
  let z2 = (b2 - a2) * x0;
  let z1 = (b1 - a1) * x0 + z2;
  for (let i = 0, j = first; i < n; i++, j += step) {
    const xi = x[j] as number;
    const y = b0 * xi + z1;
    z1 = b1 * xi - a1 * y + z2;
    z2 = b2 * xi - a2 * y;
    x[j] = y;
  }
}

/** Causal low-pass of a strided series in place (default: a plain array). */
export function lowpassCausal(
  x: Float64Array,
  cutoffHz: number,
  frameHz: number,
  n = x.length,
  offset = 0,
  stride = 1,
): Float64Array {
  pass(butter2(cutoffHz, frameHz), x, n, offset, stride, false);
  return x;
}

/** Zero-phase low-pass of a strided series in place. */
export function lowpassZeroPhase(
  x: Float64Array,
  cutoffHz: number,
  frameHz: number,
  n = x.length,
  offset = 0,
  stride = 1,
): Float64Array {
  const f = butter2(cutoffHz, frameHz);
  pass(f, x, n, offset, stride, false);
  pass(f, x, n, offset, stride, true);
  return x;
}

/** lowpassZeroPhase of each of the three interleaved channels of x ([x, y, z, x, y, z, ...], n
 * frames) in place: the same arithmetic per channel as three strided calls, in one loop (the
 * three recursions run side by side). */
export function lowpassZeroPhase3(
  x: Float64Array,
  cutoffHz: number,
  frameHz: number,
  n = Math.floor(x.length / 3),
): Float64Array {
  if (n === 0) return x;
  const { b0, b1, b2, a1, a2 } = butter2(cutoffHz, frameHz);
  for (const backward of [false, true]) {
    const first = backward ? 3 * (n - 1) : 0;
    const step = backward ? -3 : 3;
    const x0 = x[first] as number;
    const y0 = x[first + 1] as number;
    const w0 = x[first + 2] as number;
    let p2 = (b2 - a2) * x0;
    let p1 = (b1 - a1) * x0 + p2;
    let q2 = (b2 - a2) * y0;
    let q1 = (b1 - a1) * y0 + q2;
    let r2 = (b2 - a2) * w0;
    let r1 = (b1 - a1) * w0 + r2;
    for (let i = 0, j = first; i < n; i++, j += step) {
      const xi = x[j] as number;
      const yi = x[j + 1] as number;
      const wi = x[j + 2] as number;
      const u = b0 * xi + p1;
      const v = b0 * yi + q1;
      const w = b0 * wi + r1;
      p1 = b1 * xi - a1 * u + p2;
      q1 = b1 * yi - a1 * v + q2;
      r1 = b1 * wi - a1 * w + r2;
      p2 = b2 * xi - a2 * u;
      q2 = b2 * yi - a2 * v;
      r2 = b2 * wi - a2 * w;
      x[j] = u;
      x[j + 1] = v;
      x[j + 2] = w;
    }
  }
  return x;
}

/** The live form: one channel, one sample at a time, no allocation per sample. */
export class LowpassLive {
  private readonly f: Biquad;
  private z1 = 0;
  private z2 = 0;
  private started = false;

  constructor(cutoffHz: number, frameHz: number) {
    this.f = butter2(cutoffHz, frameHz);
  }

  push(x: number): number {
    const { b0, b1, b2, a1, a2 } = this.f;
    if (!this.started) {
      this.z2 = (b2 - a2) * x;
      this.z1 = (b1 - a1) * x + this.z2;
      this.started = true;
    }
    const y = b0 * x + this.z1;
    this.z1 = b1 * x - a1 * y + this.z2;
    this.z2 = b2 * x - a2 * y;
    return y;
  }

  reset(): void {
    this.started = false;
  }
}

/** 1 / the median step of frame times (s). */
export function frameRateHz(tS: ArrayLike<number>): number {
  const n = tS.length;
  if (n < 2) throw new RangeError('the frame rate needs at least two frames');
  const d = new Float64Array(n - 1);
  for (let i = 1; i < n; i++) d[i - 1] = (tS[i] as number) - (tS[i - 1] as number);
  d.sort();
  const m = d.length;
  const median =
    m % 2 ? (d[(m - 1) >> 1] as number) : 0.5 * ((d[m / 2 - 1] as number) + (d[m / 2] as number));
  return 1 / median;
}
