/**
 * DC restoration: the sound card's AC coupling identified from the sync channel, and its exact
 * inverse (Python twin: server/accmocap/decode/dc_restore.py).
 *
 * DESIGN.md section 1. The sync is a known square wave that went through the same high-pass as
 * the data channel, so its droop between edges tells the path's time constants. Many cycles are
 * folded on their edges and the median taken; the periodic steady-state responses of a first- and
 * of a second-order high-pass to a square wave are fitted to it (corner, Q, amplitude), and the
 * better fit is the coupling. The data channel is then filtered with the exact inverse, which
 * integrates, so every cycle is re-anchored on the reference slot afterwards (reanchor.ts).
 */
import type { CycleTable } from './cycles';
import { fftInPlace } from './fft';
import { medianInPlace } from './stats';
import { tuning } from './tuning';

/** Grid points per cycle of the folded sync profile. */
export const FOLD_POINTS = tuning('coupling', 'fold_points');
/** Part of each half cycle the fit uses: away from the edges (ringing, 555 jitter). */
const FIT_FROM = tuning('coupling', 'fit_from');
const FIT_TO = tuning('coupling', 'fit_to');
/** Below this corner (Hz) the path counts as DC coupled: nothing to undo. */
const DC_COUPLED_BELOW_HZ = tuning('coupling', 'dc_coupled_below_hz');
/** A second-order model must explain the droop this much better to be kept. */
const SECOND_ORDER_GAIN = tuning('coupling', 'second_order_gain');
/** The first-order model's Q, by convention (Python: 0.7071). */
const Q_FIRST_ORDER = tuning('coupling', 'q_first_order');
/** The coarse grid the fit starts from (Python: np.geomspace(0.05, 60, 40) and these Qs). */
const GRID_CORNERS = tuning('coupling', 'grid_corners');
const GRID_LOW_HZ = tuning('coupling', 'grid_low_hz');
const GRID_HIGH_HZ = tuning('coupling', 'grid_high_hz');
const GRID_QS = [0.08, 0.15, 0.3, 0.45, 0.5, 0.6, Q_FIRST_ORDER, 0.9, 1.2, 2.0];
/** Bounds of the fit (Python's least_squares bounds). */
const CORNER_BOUNDS_HZ = [0.01, 200] as const;
const Q_BOUNDS = [0.02, 10] as const;

export interface Coupling {
  order: number; // 0 DC coupled, 1 or 2 stages
  cornerHz: number; // Hz, the high-pass corner (order 2: the natural frequency)
  q: number; // quality factor of the second-order model
  syncAmplitudeFs: number; // half the sync swing before the coupling, full scale
  fitRmsFs: number; // rms residual of the fit on the folded sync, full scale
}

/**
 * Periodic steady-state responses of a high-pass to a square wave that is -1 in the first half
 * cycle and +1 in the second, on a grid of `points` per cycle (exact for the bilinear filter on
 * that grid: the square wave's spectrum times the frequency response).
 */
export class SquareResponse {
  private readonly specRe: Float64Array;
  private readonly specIm: Float64Array;
  private readonly omega: Float64Array; // rad/s, the analog frequency of each bin
  private readonly re: Float64Array;
  private readonly im: Float64Array;

  constructor(
    cycleHz: number,
    readonly points: number,
  ) {
    const fsGrid = points * cycleHz;
    const re = new Float64Array(points);
    const im = new Float64Array(points);
    for (let i = 0; i < points; i++) re[i] = i < points / 2 ? -1 : 1;
    fftInPlace(re, im, false);
    const bins = points / 2 + 1;
    this.specRe = re.slice(0, bins);
    this.specIm = im.slice(0, bins);
    this.omega = new Float64Array(bins);
    for (let k = 0; k < bins; k++) {
      // bilinear transform: digital frequency k/points maps to analog 2 fs tan(pi k / points)
      this.omega[k] = 2 * fsGrid * Math.tan(Math.min((Math.PI * k) / points, Math.PI / 2 - 1e-9));
    }
    this.re = new Float64Array(points);
    this.im = new Float64Array(points);
  }

  /** The response, whole cycle, into `out` (length points). */
  evaluate(order: number, cornerHz: number, q: number, out: Float64Array): void {
    const n = this.points;
    const bins = n / 2 + 1;
    const w = 2 * Math.PI * cornerHz;
    const re = this.re;
    const im = this.im;
    for (let k = 0; k < bins; k++) {
      const om = this.omega[k] as number;
      // h = s / (s + w) or s^2 / (s^2 + s w / q + w^2), s = j om
      let hr: number;
      let hi: number;
      if (order === 1) {
        // j om / (w + j om)
        const den = w * w + om * om;
        hr = (om * om) / den;
        hi = (om * w) / den;
      } else {
        // -om^2 / ((w^2 - om^2) + j om w / q)
        const dr = w * w - om * om;
        const di = (om * w) / q;
        const den = dr * dr + di * di;
        hr = (-om * om * dr) / den;
        hi = (om * om * di) / den;
      }
      if (!Number.isFinite(hr) || !Number.isFinite(hi)) {
        hr = 1;
        hi = 0;
      }
      const sr = this.specRe[k] as number;
      const si = this.specIm[k] as number;
      re[k] = sr * hr - si * hi;
      im[k] = sr * hi + si * hr;
    }
    // irfft: the imaginary parts of the DC and Nyquist bins are ignored
    im[0] = 0;
    im[bins - 1] = 0;
    for (let k = 1; k < bins - 1; k++) {
      re[n - k] = re[k] as number;
      im[n - k] = -(im[k] as number);
    }
    fftInPlace(re, im, true);
    for (let i = 0; i < n; i++) out[i] = (re[i] as number) / n;
  }
}

/** Median of the sync over many cycles, each half cycle resampled on its own edges. */
export function foldSync(
  sync: ArrayLike<number>,
  n: number,
  cycles: CycleTable,
  points: number = FOLD_POINTS,
): Float64Array {
  const half = points / 2;
  const c = cycles.count;
  const column = new Float64Array(c);
  const out = new Float64Array(points);
  for (let p = 0; p < points; p++) {
    const u = (p % half) / half;
    for (let i = 0; i < c; i++) {
      const t =
        p < half
          ? (cycles.fall[i] as number) +
            ((cycles.rise[i] as number) - (cycles.fall[i] as number)) * u
          : (cycles.rise[i] as number) +
            ((cycles.nextFall[i] as number) - (cycles.rise[i] as number)) * u;
      let i0 = Math.floor(t);
      i0 = Math.min(Math.max(i0, 0), n - 2);
      const frac = t - i0;
      column[i] = (sync[i0] as number) * (1 - frac) + (sync[i0 + 1] as number) * frac;
    }
    out[p] = medianInPlace(column, c);
  }
  return out;
}

interface Fit {
  cornerHz: number;
  q: number;
  amp: number;
  rms: number;
}

/** Fit first- and second-order high-pass models to the folded sync profile. */
export function identifyCoupling(profile: Float64Array, cycleHz: number): Coupling {
  const points = profile.length;
  const half = points / 2;
  // The antisymmetric part: a linear time-invariant path keeps x(t + T/2) = -x(t) of a 50 %
  // square wave; what is not antisymmetric (DC offsets, even harmonics) is not the coupling.
  const idx: number[] = [];
  for (let i = 0; i < half; i++) {
    const u = i / half;
    if (u >= FIT_FROM && u <= FIT_TO) idx.push(i);
  }
  const m = idx.length;
  const p = new Float64Array(m);
  idx.forEach((i, j) => {
    p[j] = 0.5 * ((profile[i] as number) - (profile[i + half] as number));
  });
  const model = new SquareResponse(cycleHz, points);
  const full = new Float64Array(points);
  const g = new Float64Array(m);

  /** Least-squares amplitude of the model and the residual p - amp g, into r. */
  const project = (order: number, cornerHz: number, q: number, r: Float64Array): number => {
    model.evaluate(order, cornerHz, q, full);
    let gp = 0;
    let gg = 0;
    for (let j = 0; j < m; j++) {
      const v = full[idx[j] as number] as number;
      g[j] = v;
      gp += v * (p[j] as number);
      gg += v * v;
    }
    const amp = gp / gg;
    for (let j = 0; j < m; j++) r[j] = (p[j] as number) - amp * (g[j] as number);
    return amp;
  };
  const r0 = new Float64Array(m);
  const cost = (order: number, cornerHz: number, q: number): number => {
    project(order, cornerHz, q, r0);
    let s = 0;
    for (let j = 0; j < m; j++) s += (r0[j] as number) * (r0[j] as number);
    return s;
  };

  const fit = (order: number): Fit => {
    const logLo = Math.log10(GRID_LOW_HZ);
    const logHi = Math.log10(GRID_HIGH_HZ);
    const step = (logHi - logLo) / (GRID_CORNERS - 1);
    const qs = order === 1 ? [Q_FIRST_ORDER] : GRID_QS;
    let best = Infinity;
    let fc0 = GRID_LOW_HZ;
    let q0 = Q_FIRST_ORDER;
    for (let i = 0; i < GRID_CORNERS; i++) {
      const fc =
        i === 0 ? GRID_LOW_HZ : i === GRID_CORNERS - 1 ? GRID_HIGH_HZ : 10 ** (logLo + i * step);
      for (const q of qs) {
        const c = cost(order, fc, q);
        if (c < best) {
          best = c;
          fc0 = fc;
          q0 = q;
        }
      }
    }
    // Levenberg-Marquardt on log(corner) (and log(Q)) within the bounds.
    const dims = order === 1 ? 1 : 2;
    const lo = [Math.log(CORNER_BOUNDS_HZ[0]), Math.log(Q_BOUNDS[0])];
    const hi = [Math.log(CORNER_BOUNDS_HZ[1]), Math.log(Q_BOUNDS[1])];
    const theta = [Math.log(fc0), Math.log(q0)];
    const params = (th: number[]): [number, number] => [
      Math.exp(th[0] as number),
      dims === 1 ? Q_FIRST_ORDER : Math.exp(th[1] as number),
    ];
    const clamp = (th: number[]): void => {
      for (let d = 0; d < dims; d++) {
        th[d] = Math.min(Math.max(th[d] as number, lo[d] as number), hi[d] as number);
      }
    };
    const r = new Float64Array(m);
    const jac = [new Float64Array(m), new Float64Array(m)];
    const rp = new Float64Array(m);
    const rm = new Float64Array(m);
    let [fc, q] = params(theta);
    project(order, fc, q, r);
    let c = 0;
    for (let j = 0; j < m; j++) c += (r[j] as number) ** 2;
    let lambda = 1e-3;
    for (let iter = 0; iter < 200; iter++) {
      // central-difference Jacobian in log parameters
      for (let d = 0; d < dims; d++) {
        const h = 1e-6;
        const tp = theta.slice();
        const tm = theta.slice();
        tp[d] = (tp[d] as number) + h;
        tm[d] = (tm[d] as number) - h;
        const [fp, qp] = params(tp);
        const [fm, qm] = params(tm);
        project(order, fp, qp, rp);
        project(order, fm, qm, rm);
        const col = jac[d] as Float64Array;
        for (let j = 0; j < m; j++) col[j] = ((rp[j] as number) - (rm[j] as number)) / (2 * h);
      }
      const a00 = dot(jac[0] as Float64Array, jac[0] as Float64Array);
      const a01 = dims === 2 ? dot(jac[0] as Float64Array, jac[1] as Float64Array) : 0;
      const a11 = dims === 2 ? dot(jac[1] as Float64Array, jac[1] as Float64Array) : 1;
      const b0 = -dot(jac[0] as Float64Array, r);
      const b1 = dims === 2 ? -dot(jac[1] as Float64Array, r) : 0;
      let improved = false;
      let stepSize = 0;
      for (let tries = 0; tries < 30; tries++) {
        const d00 = a00 * (1 + lambda);
        const d11 = a11 * (1 + lambda);
        const det = d00 * d11 - a01 * a01;
        const s0 = dims === 2 ? (b0 * d11 - a01 * b1) / det : b0 / d00;
        const s1 = dims === 2 ? (d00 * b1 - a01 * b0) / det : 0;
        const trial = [(theta[0] as number) + s0, (theta[1] as number) + s1];
        clamp(trial);
        const [ft, qt] = params(trial);
        const ct = cost(order, ft, qt);
        if (ct < c) {
          stepSize = Math.hypot(
            (trial[0] as number) - (theta[0] as number),
            (trial[1] as number) - (theta[1] as number),
          );
          theta[0] = trial[0] as number;
          theta[1] = trial[1] as number;
          const relDrop = (c - ct) / Math.max(c, 1e-300);
          c = ct;
          lambda = Math.max(lambda / 3, 1e-12);
          improved = true;
          if (relDrop < 1e-15) stepSize = 0;
          break;
        }
        lambda *= 4;
      }
      [fc, q] = params(theta);
      project(order, fc, q, r);
      if (!improved || stepSize < 1e-13) break;
    }
    [fc, q] = params(theta);
    const amp = project(order, fc, q, r);
    let ss = 0;
    for (let j = 0; j < m; j++) ss += (r[j] as number) ** 2;
    return { cornerHz: fc, q, amp, rms: Math.sqrt(ss / m) };
  };

  const f1 = fit(1);
  const f2 = fit(2);
  if (f2.rms < SECOND_ORDER_GAIN * f1.rms && f2.cornerHz >= DC_COUPLED_BELOW_HZ) {
    return {
      order: 2,
      cornerHz: f2.cornerHz,
      q: f2.q,
      syncAmplitudeFs: Math.abs(f2.amp),
      fitRmsFs: f2.rms,
    };
  }
  if (f1.cornerHz < DC_COUPLED_BELOW_HZ) {
    return {
      order: 0,
      cornerHz: 0.0,
      q: Q_FIRST_ORDER,
      syncAmplitudeFs: Math.abs(f1.amp),
      fitRmsFs: f1.rms,
    };
  }
  return {
    order: 1,
    cornerHz: f1.cornerHz,
    q: Q_FIRST_ORDER,
    syncAmplitudeFs: Math.abs(f1.amp),
    fitRmsFs: f1.rms,
  };
}

function dot(a: Float64Array, b: Float64Array): number {
  let s = 0;
  for (let i = 0; i < a.length; i++) s += (a[i] as number) * (b[i] as number);
  return s;
}

/**
 * The exact inverse of the identified coupling, one sample at a time.
 *
 * H(z) = g (1 - z^-1)^n / A(z) (the bilinear transform of the analog high-pass), so
 * H^-1 = (A(z) / g) / (1 - z^-1)^n: an FIR followed by n running sums, run as one recursive
 * filter (direct form II transposed, like scipy's lfilter). The running sums' constants are
 * arbitrary, which is why every cycle is re-anchored on the reference slot afterwards.
 */
export class InverseCoupling {
  readonly order: number;
  private readonly b0: number;
  private readonly b1: number;
  private readonly b2: number;
  private readonly a1: number;
  private readonly a2: number;
  private z0 = 0;
  private z1 = 0;

  constructor(coupling: Coupling, fsHz: number) {
    this.order = coupling.order;
    const w = 2 * Math.PI * coupling.cornerHz;
    const k = 2 * fsHz;
    if (this.order === 1) {
      // s/(s + w) -> (k (1 - z^-1)) / ((k + w) + (w - k) z^-1)
      this.b0 = (k + w) / k;
      this.b1 = (w - k) / k;
      this.b2 = 0;
      this.a1 = -1;
      this.a2 = 0;
    } else if (this.order === 2) {
      // s^2/(s^2 + (w/q) s + w^2) -> k^2 (1 - z^-1)^2 / (d0 + d1 z^-1 + d2 z^-2)
      const kk = k * k;
      const wq = (w * k) / coupling.q;
      const ww = w * w;
      this.b0 = (kk + wq + ww) / kk;
      this.b1 = (2 * ww - 2 * kk) / kk;
      this.b2 = (kk - wq + ww) / kk;
      this.a1 = -2;
      this.a2 = 1;
    } else {
      this.b0 = 1;
      this.b1 = 0;
      this.b2 = 0;
      this.a1 = 0;
      this.a2 = 0;
    }
  }

  /** One sample in, the restored sample out; samples must be consecutive. */
  step(y: number): number {
    if (this.order === 0) return y;
    const x = this.b0 * y + this.z0;
    this.z0 = this.b1 * y - this.a1 * x + this.z1;
    this.z1 = this.b2 * y - this.a2 * x;
    return x;
  }
}
