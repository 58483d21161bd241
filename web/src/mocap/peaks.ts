/**
 * Acceleration curves and their peaks, for retiming (DESIGN.md section 2 item 6, section 5):
 * a take's sensor gives |a| − 1 (g) from range-calibrated readings; an animation's point gives
 * the paper's |d²x/dt²| (m/s²) and the specific force |d²x/dt² − g| / g that an accelerometer
 * there would read. Peaks are picked on the curve lightly smoothed (zero-phase low-pass), with a
 * minimum spacing in seconds and a minimum prominence: the largest of an absolute floor,
 * `noiseFactor` noise floors (the raw curve's white-noise standard deviation, 1.4826 MAD of its
 * first differences over √2) and `relativeProminence` of the smoothed curve's range.
 *
 * `findPeaks` is scipy.signal.find_peaks with `distance` and `prominence` (the same local
 * maxima, plateaus taken at their middle, the higher peak winning within the distance, then
 * the prominence test), so both sides pick the very same peaks.
 *
 * Python twin: server/accmocap/mocap/peaks.py (shared/vectors/mocap.peaks, mocap.point_curves).
 */
import { lowpassZeroPhase, lowpassZeroPhase3 } from './smoothing';

export const G_MPS2 = 9.80665; // standard gravity, m/s²; global z is up
const MAD_TO_STD = 1.4826;

export interface PeakSettings {
  smoothHz: number; // Hz, zero-phase low-pass before picking (0: none)
  minSpacingS: number; // s
  noiseFactor: number; // prominence of at least this many noise floors
  relativeProminence: number; // ... and this fraction of the smoothed curve's range
  minProminence: number; // ... and at least this, in the curve's units
}

export const DEFAULT_PEAK_SETTINGS: Readonly<PeakSettings> = {
  smoothHz: 6,
  minSpacingS: 0.2,
  noiseFactor: 5,
  relativeProminence: 0.08,
  minProminence: 1e-3,
};

export interface Peaks {
  index: number[]; // frame index of each peak, increasing
  tS: number[]; // s
  height: number[]; // the smoothed curve there
  prominence: number[];
  noiseFloor: number; // curve units
  threshold: number; // the prominence a peak needed
  smoothed: Float64Array;
}

// numpy's norm is sqrt(x² + y² + z²), not Math.hypot's scaled sum: the same here.
const norm3 = (x: number, y: number, z: number): number => Math.sqrt(x * x + y * y + z * z);

/** |a| − 1 per frame of interleaved readings [x, y, z, x, y, z, ...] in g. */
export function sensorCurveG(aG: ArrayLike<number>): Float64Array {
  const n = Math.floor(aG.length / 3);
  const out = new Float64Array(n);
  for (let i = 0; i < n; i++) {
    const x = aG[3 * i] as number;
    const y = aG[3 * i + 1] as number;
    const z = aG[3 * i + 2] as number;
    out[i] = norm3(x, y, z) - 1;
  }
  return out;
}

/** d²x/dt² of interleaved positions (m) at frameHz, central differences, ends repeated; into
 * `out` (3 per frame) when given. */
export function pointAcceleration(
  pM: ArrayLike<number>,
  frameHz: number,
  out: Float64Array = new Float64Array(3 * Math.floor(pM.length / 3)),
): Float64Array {
  const n = Math.floor(pM.length / 3);
  if (n < 3) throw new RangeError('an acceleration needs at least three frames');
  const f2 = frameHz * frameHz;
  for (let j = 3; j < 3 * (n - 1); j++) {
    out[j] = ((pM[j + 3] as number) - 2 * (pM[j] as number) + (pM[j - 3] as number)) * f2;
  }
  out.copyWithin(0, 3, 6);
  out.copyWithin(3 * (n - 1), 3 * (n - 2), 3 * (n - 1));
  return out;
}

/** The paper's |d²x/dt²| of a point, m/s². */
export function pointAccelMagnitudeMps2(pM: ArrayLike<number>, frameHz: number): Float64Array {
  const acc = pointAcceleration(pM, frameHz);
  const out = new Float64Array(acc.length / 3);
  for (let i = 0; i < out.length; i++) {
    out[i] = norm3(acc[3 * i] as number, acc[3 * i + 1] as number, acc[3 * i + 2] as number);
  }
  return out;
}

/** |d²x/dt² − g| / g of a point (global z up), g. */
export function pointSpecificForceG(pM: ArrayLike<number>, frameHz: number): Float64Array {
  const acc = pointAcceleration(pM, frameHz);
  const out = new Float64Array(acc.length / 3);
  for (let i = 0; i < out.length; i++) {
    const z = (acc[3 * i + 2] as number) + G_MPS2;
    out[i] = norm3(acc[3 * i] as number, acc[3 * i + 1] as number, z) / G_MPS2;
  }
  return out;
}

/**
 * How fast a 3-axis specific force (interleaved [x, y, z, ...]) turns, weighted by its size:
 * |f × f'| / |f| per frame, in f's units per second (|f| times its direction's angular rate;
 * at rest, 1 g, rad/s); f' by central differences, one-sided at the ends (numpy's gradient).
 * A fixed rotation of the frame (a sensor's mounting) leaves it unchanged.
 */
export function turnRate(
  f: ArrayLike<number>,
  frameHz: number,
  out: Float64Array = new Float64Array(Math.floor(f.length / 3)),
): Float64Array {
  const n = Math.floor(f.length / 3);
  if (n < 2) return out.fill(0, 0, n);
  for (let i = 0; i < n; i++) {
    const lo = 3 * (i === 0 ? 0 : i - 1);
    const hi = 3 * (i === n - 1 ? n - 1 : i + 1);
    const h = i === 0 || i === n - 1 ? 1 : 2;
    const dx = (((f[hi] as number) - (f[lo] as number)) / h) * frameHz;
    const dy = (((f[hi + 1] as number) - (f[lo + 1] as number)) / h) * frameHz;
    const dz = (((f[hi + 2] as number) - (f[lo + 2] as number)) / h) * frameHz;
    const x = f[3 * i] as number;
    const y = f[3 * i + 1] as number;
    const z = f[3 * i + 2] as number;
    const cross = norm3(y * dz - z * dy, z * dx - x * dz, x * dy - y * dx);
    out[i] = cross / Math.max(norm3(x, y, z), 1e-9);
  }
  return out;
}

/**
 * The specific force (d²x/dt² − g) / g of a point (interleaved, m, global z up) in its bone's
 * frame, interleaved; boneRot: 9 per frame, row-major, global <- bone. What a sensor riding the
 * bone reads, up to its mounting rotation (which turnRate does not see).
 */
export function boneSpecificForceG(
  pM: ArrayLike<number>,
  boneRot: ArrayLike<number>,
  frameHz: number,
): Float64Array {
  const acc = pointAcceleration(pM, frameHz);
  const n = acc.length / 3;
  const out = new Float64Array(3 * n);
  for (let i = 0; i < n; i++) {
    const fx = (acc[3 * i] as number) / G_MPS2;
    const fy = (acc[3 * i + 1] as number) / G_MPS2;
    const fz = (acc[3 * i + 2] as number) / G_MPS2 + 1;
    const r = 9 * i;
    for (let c = 0; c < 3; c++) {
      out[3 * i + c] =
        (boneRot[r + c] as number) * fx +
        (boneRot[r + 3 + c] as number) * fy +
        (boneRot[r + 6 + c] as number) * fz;
    }
  }
  return out;
}

/**
 * The turn curve of retiming (a channel beside |a| − 1): the 3-axis specific force
 * (interleaved) low-passed at turnHz, its turnRate, low-passed at smoothHz (0: neither).
 */
export function turnCurve(
  f: ArrayLike<number>,
  frameHz: number,
  turnHz: number,
  smoothHz: number,
): Float64Array {
  return turnCurveInPlace(Float64Array.from(f), frameHz, turnHz, smoothHz);
}

/** turnCurve of f (interleaved), low-passing f itself; the curve into `out` when given. */
export function turnCurveInPlace(
  f: Float64Array,
  frameHz: number,
  turnHz: number,
  smoothHz: number,
  out?: Float64Array,
): Float64Array {
  const n = Math.floor(f.length / 3);
  if (turnHz > 0 && n) {
    const hz = Math.min(turnHz, 0.45 * frameHz);
    lowpassZeroPhase3(f, hz, frameHz, n);
  }
  const rate = turnRate(f, frameHz, out);
  if (smoothHz > 0 && n) lowpassZeroPhase(rate, Math.min(smoothHz, 0.45 * frameHz), frameHz, n);
  return rate;
}

function median(values: Float64Array): number {
  const s = Float64Array.from(values).sort();
  const m = s.length;
  if (m === 0) return NaN;
  return m % 2
    ? (s[(m - 1) >> 1] as number)
    : ((s[m / 2 - 1] as number) + (s[m / 2] as number)) / 2;
}

/** White-noise standard deviation of a curve, from the MAD of its first differences. */
export function noiseFloor(x: ArrayLike<number>): number {
  if (x.length < 2) return 0;
  const d = new Float64Array(x.length - 1);
  for (let i = 1; i < x.length; i++) d[i - 1] = (x[i] as number) - (x[i - 1] as number);
  const med = median(d);
  for (let i = 0; i < d.length; i++) d[i] = Math.abs((d[i] as number) - med);
  return (MAD_TO_STD * median(d)) / Math.SQRT2;
}

/** scipy's _local_maxima_1d: indices of local maxima, a plateau at its middle (rounded down). */
function localMaxima(x: ArrayLike<number>): number[] {
  const out: number[] = [];
  const iMax = x.length - 1;
  let i = 1;
  while (i < iMax) {
    if ((x[i - 1] as number) < (x[i] as number)) {
      let ahead = i + 1;
      while (ahead < iMax && x[ahead] === x[i]) ahead++;
      if ((x[ahead] as number) < (x[i] as number)) {
        out.push((i + ahead - 1) >> 1);
        i = ahead;
      }
    }
    i++;
  }
  return out;
}

/** scipy's _select_by_peak_distance: the higher peak wins within `distance` samples. */
function selectByDistance(x: ArrayLike<number>, peaks: number[], distance: number): boolean[] {
  const d = Math.ceil(distance);
  const keep = peaks.map(() => true);
  const order = peaks.map((_, k) => k);
  order.sort(
    (a, b) => (x[peaks[a] as number] as number) - (x[peaks[b] as number] as number) || a - b,
  );
  for (let r = order.length - 1; r >= 0; r--) {
    const j = order[r] as number;
    if (!keep[j]) continue;
    const pj = peaks[j] as number;
    for (let k = j - 1; k >= 0 && pj - (peaks[k] as number) < d; k--) keep[k] = false;
    for (let k = j + 1; k < peaks.length && (peaks[k] as number) - pj < d; k++) keep[k] = false;
  }
  return keep;
}

/** scipy's _peak_prominences without a window. */
function prominenceOf(x: ArrayLike<number>, peak: number): number {
  const h = x[peak] as number;
  let leftMin = h;
  for (let i = peak; i >= 0 && (x[i] as number) <= h; i--) {
    if ((x[i] as number) < leftMin) leftMin = x[i] as number;
  }
  let rightMin = h;
  for (let i = peak; i < x.length && (x[i] as number) <= h; i++) {
    if ((x[i] as number) < rightMin) rightMin = x[i] as number;
  }
  return h - Math.max(leftMin, rightMin);
}

/** scipy.signal.find_peaks(x, distance, prominence): indices and prominences. */
export function findPeaks(
  x: ArrayLike<number>,
  distance: number,
  minProminence: number,
): { index: number[]; prominence: number[] } {
  let peaks = localMaxima(x);
  const keep = selectByDistance(x, peaks, distance);
  peaks = peaks.filter((_, k) => keep[k]);
  const index: number[] = [];
  const prominence: number[] = [];
  for (const p of peaks) {
    const prom = prominenceOf(x, p);
    if (minProminence <= prom) {
      index.push(p);
      prominence.push(prom);
    }
  }
  return { index, prominence };
}

/** Peaks of a curve sampled at frameHz (times tS, default i / frameHz). */
export function findCurvePeaks(
  x: ArrayLike<number>,
  frameHz: number,
  tS?: ArrayLike<number>,
  settings: Readonly<PeakSettings> = DEFAULT_PEAK_SETTINGS,
): Peaks {
  const raw = Float64Array.from(x);
  const smoothed = Float64Array.from(raw);
  if (settings.smoothHz > 0 && raw.length) {
    lowpassZeroPhase(smoothed, Math.min(settings.smoothHz, 0.45 * frameHz), frameHz);
  }
  const floor = noiseFloor(raw);
  let lo = Infinity;
  let hi = -Infinity;
  for (const v of smoothed) {
    if (v < lo) lo = v;
    if (v > hi) hi = v;
  }
  const spread = smoothed.length ? hi - lo : 0;
  const threshold = Math.max(
    settings.minProminence,
    settings.noiseFactor * floor,
    settings.relativeProminence * spread,
  );
  const distance = Math.max(1, settings.minSpacingS * frameHz);
  const { index, prominence } = findPeaks(smoothed, distance, threshold);
  return {
    index,
    tS: index.map((i) => (tS ? (tS[i] as number) : i / frameHz)),
    height: index.map((i) => smoothed[i] as number),
    prominence,
    noiseFloor: floor,
    threshold,
    smoothed,
  };
}
