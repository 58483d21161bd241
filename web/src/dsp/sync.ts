/**
 * What the analysis asks of a whole channel: which one is the sync, the size of its edges, its
 * rate, and its edges and cycles (Python twin: server/accmocap/decode/sync.py). These run once,
 * on the analysis window, and may allocate.
 *
 * DESIGN.md section 1: the sync is the channel with half-wave antisymmetry, x(t + T/2) = -x(t),
 * which no linear path destroys; the multiplexer staircase does not have it.
 */
import { assembleCycles, type CycleTable, type EdgeTable } from './cycles';
import { EDGE_SPAN, EdgeDetector } from './edges';
import { NOMINAL_CYCLE_HZ } from './signal';
import { rfftMagnitudes2 } from './fft';
import { percentileSorted } from './stats';

/** Robust peak-to-peak of a short difference: the size of one sync edge (full scale). */
export function syncSwing(sync: ArrayLike<number>, n: number = sync.length): number {
  const span = 2 * EDGE_SPAN;
  if (n < span + 2) return 0.0;
  const d = new Float64Array(n - span);
  for (let i = 0; i < d.length; i++) d[i] = (sync[i + span] as number) - (sync[i] as number);
  d.sort();
  const hi = percentileSorted(d, 99.7);
  const lo = percentileSorted(d, 0.3);
  return Math.max(hi, -lo);
}

/** Edges of the sync in `sync` (one channel), as columns. */
export function findEdges(
  sync: ArrayLike<number>,
  swingFs: number,
  minSep: number,
  n: number = sync.length,
): EdgeTable {
  const pos: number[] = [];
  const rising: number[] = [];
  const step: number[] = [];
  if (n >= 8 * EDGE_SPAN + 2 && swingFs > 0) {
    const detector = new EdgeDetector(swingFs, minSep, {
      onEdge(p, r, s) {
        pos.push(p);
        rising.push(r ? 1 : 0);
        step.push(s);
      },
    });
    for (let i = 0; i < n; i++) detector.push(sync[i] as number);
    detector.flush();
  }
  return {
    pos: Float64Array.from(pos),
    rising: Uint8Array.from(rising),
    step: Float64Array.from(step),
    count: pos.length,
  };
}

/** Edges and the cycles they make. */
export function findCycles(
  sync: ArrayLike<number>,
  swingFs: number,
  minSep: number,
  n: number = sync.length,
): CycleTable {
  return assembleCycles(findEdges(sync, swingFs, minSep, n));
}

/** How much x(t + T/2) = -x(t): -1 for the sync square wave (any coupling keeps it), far from
 * -1 for the multiplexer staircase. */
export function halfWaveAntisymmetry(x: ArrayLike<number>, n: number, halfPeriod: number): number {
  const k = Math.floor(halfPeriod);
  const frac = halfPeriod - k;
  if (n <= k + 2) return 0.0;
  const m = n - k - 1;
  let sa = 0;
  let sb = 0;
  for (let i = 0; i < m; i++) {
    sa += x[i] as number;
    sb += (1 - frac) * (x[k + i] as number) + frac * (x[k + 1 + i] as number);
  }
  const ma = sa / m;
  const mb = sb / m;
  let ab = 0;
  let aa = 0;
  let bb = 0;
  for (let i = 0; i < m; i++) {
    const a = (x[i] as number) - ma;
    const b = (1 - frac) * (x[k + i] as number) + frac * (x[k + 1 + i] as number) - mb;
    ab += a * b;
    aa += a * a;
    bb += b * b;
  }
  const den = Math.sqrt(aa * bb);
  return den > 0 ? ab / den : 0.0;
}

/** The Hann-windowed, mean-free first n samples (np.hanning(n) * (x - x.mean())). */
function windowed(x: ArrayLike<number>, n: number): Float64Array {
  let mean = 0;
  for (let i = 0; i < n; i++) mean += x[i] as number;
  mean /= n;
  const w = new Float64Array(n);
  for (let i = 0; i < n; i++) {
    w[i] = ((x[i] as number) - mean) * (0.5 - 0.5 * Math.cos((2 * Math.PI * i) / (n - 1)));
  }
  return w;
}

/** The cycle rate from a spectrum: its strongest line within a factor of four of the nominal
 * rate (wide, so that a file whose header has the wrong sample rate is still recognised and can
 * be told so), refined by a parabola through the log magnitudes. */
function peakHz(spec: Float64Array, n: number, fs: number): number | null {
  const nominal = NOMINAL_CYCLE_HZ;
  let best = -1;
  let bestMag = -Infinity;
  for (let k = 0; k < spec.length; k++) {
    const f = k / (n * (1.0 / fs)); // np.fft.rfftfreq
    if (!(f > nominal / 4 && f < nominal * 4)) continue;
    if ((spec[k] as number) > bestMag) {
      bestMag = spec[k] as number;
      best = k;
    }
  }
  if (best < 0) return null;
  let delta = 0.0;
  if (best > 0 && best < spec.length - 1) {
    const a = Math.log((spec[best - 1] as number) + 1e-30);
    const b = Math.log(bestMag + 1e-30);
    const c = Math.log((spec[best + 1] as number) + 1e-30);
    const den = a - 2 * b + c;
    delta = den !== 0 ? (0.5 * (a - c)) / den : 0.0;
  }
  return ((best + delta) * fs) / n;
}

/** The cycle rate (Hz) of each of two channels (their first n samples), or null where there are
 * too few samples (Python: fundamental_hz, once per channel; here one transform for both). */
export function fundamentalHz2(
  a: ArrayLike<number>,
  b: ArrayLike<number>,
  n: number,
  fs: number,
): [number | null, number | null] {
  if (n < (fs / NOMINAL_CYCLE_HZ) * 8) return [null, null];
  const [sa, sb] = rfftMagnitudes2(windowed(a, n), windowed(b, n));
  return [peakHz(sa, n, fs), peakHz(sb, n, fs)];
}
