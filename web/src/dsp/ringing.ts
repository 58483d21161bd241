/**
 * The anti-aliasing filter's ringing: measured on the restored sync, taken out of the slot
 * levels (Python twin: server/accmocap/decode/ringing.py).
 *
 * DESIGN.md section 1: a steep linear-phase anti-aliasing filter rings at every slot transition.
 * At 8 kHz a slot is 8 samples and the ringing of both neighbouring transitions reaches into
 * every window, so a window average is a weighted sum of the slot and its neighbours. The path
 * is linear and time-invariant, so every transition rings alike: the restored sync shows that
 * step response S at sub-sample resolution (its edges fall at every fractional phase). Knowing S
 * and where each boundary lies, the window averages are a known linear mix of the slot levels,
 * which is unmixed in a few fixed-point steps (the mix is close to the identity).
 */
import { slotBounds, type CycleTable } from './cycles';
import { SLOTS_PER_CYCLE } from './signal';
import { slotLevels, slotWindows } from './slots';
import { interp, medianInPlace, roundHalfEven } from './stats';
import { tuning } from './tuning';

/** Fractional phases of a boundary relative to the sample grid. */
const PHASES = tuning('ringing', 'phases');
/** Grid step (samples) of the tabulated window integral. */
const U_STEP = tuning('ringing', 'u_step');
/** Boundaries on each side of a slot whose ringing is taken into account. */
export const REACH = tuning('ringing', 'reach');
/** Below this worst-case leak the correction is skipped. */
export const MIN_LEAK = tuning('ringing', 'min_leak');
/** Only slots shorter than this (samples) are corrected (see ringing.py for the measurements). */
export const MAX_SAMPLES_PER_SLOT = tuning('ringing', 'max_samples_per_slot');
const ITERATIONS = tuning('ringing', 'iterations');
/** Offsets d of the boundaries k + d that leak into slot k: -REACH + 1 .. REACH. */
const DS = 2 * REACH;
/** Cycles of context the unmixing of one cycle takes: the one before and the one after. */
const LOCAL_ROWS = 3;

export interface StepResponse {
  halfWidth: number; // samples: S is 0 before -halfWidth and 1 after it
  tau: Float64Array; // grid of S, samples from the 50 % crossing
  s: Float64Array; // the step response on that grid
  u: Float64Array; // grid of the window integral, samples
  q: Float64Array; // (PHASES x u.length) integral of the sampled (zero-order-held) step response
}

function arange(start: number, stop: number, step: number): Float64Array {
  const n = Math.max(0, Math.ceil((stop - start) / step));
  const out = new Float64Array(n);
  for (let i = 0; i < n; i++) out[i] = start + i * step;
  return out;
}

/**
 * S(tau) from the restored sync `xs`: the samples near every edge, measured from a baseline
 * through the plateaus, scaled by the swing and binned by their distance from the edge.
 */
export function measureStepResponse(
  xs: Float64Array,
  n: number,
  cycles: CycleTable,
  halfWidth: number,
): StepResponse | null {
  const k = halfWidth;
  const c = cycles.count;
  if (c < 50) return null;
  const bounds = new Float64Array(SLOTS_PER_CYCLE + 1);
  const wa = new Float64Array(SLOTS_PER_CYCLE);
  const wb = new Float64Array(SLOTS_PER_CYCLE);
  const lv = new Float64Array(SLOTS_PER_CYCLE);
  const ce = new Float64Array(SLOTS_PER_CYCLE);
  const lo = new Float64Array(c);
  const hi = new Float64Array(c);
  const tLo = new Float64Array(c);
  const tHi = new Float64Array(c);
  const mean4 = (v: Float64Array, from: number): number =>
    ((v[from] as number) +
      (v[from + 1] as number) +
      (v[from + 2] as number) +
      (v[from + 3] as number)) /
    4;
  for (let i = 0; i < c; i++) {
    slotBounds(
      cycles.fall[i] as number,
      cycles.rise[i] as number,
      cycles.nextFall[i] as number,
      bounds,
    );
    slotWindows(bounds, wa, wb);
    slotLevels(xs, -1, wa, wb, lv, ce);
    lo[i] = mean4(lv, 2);
    hi[i] = mean4(lv, 10);
    tLo[i] = mean4(ce, 2);
    tHi[i] = mean4(ce, 10);
  }
  // the swing, less the drift between the two plateaus
  const diffs = new Float64Array(c);
  for (let i = 0; i < c; i++) diffs[i] = (hi[i] as number) - interp(tHi[i] as number, tLo, lo);
  const swing = medianInPlace(diffs, c);
  if (!(swing > 0)) return null;
  // the square wave's midline drifts with the inverse filter's integration constants
  const mids: [number, number][] = [];
  for (let i = 0; i < c; i++) mids.push([tLo[i] as number, (lo[i] as number) + 0.5 * swing]);
  for (let i = 0; i < c; i++) mids.push([tHi[i] as number, (hi[i] as number) - 0.5 * swing]);
  mids.sort((x, y) => x[0] - y[0]);
  const tMid = Float64Array.from(mids, (m) => m[0]);
  const vMid = Float64Array.from(mids, (m) => m[1]);
  // only cycles inside a run of whole cycles: across a dropped or repeated run the restored sync
  // jumps, and the midline between plateaus would be wrong there
  const inner: number[] = [];
  for (let i = 1; i + 1 < c; i++) {
    const joinedBefore =
      Math.abs((cycles.fall[i] as number) - (cycles.nextFall[i - 1] as number)) < 1.0;
    const joinedAfter =
      Math.abs((cycles.fall[i + 1] as number) - (cycles.nextFall[i] as number)) < 1.0;
    if (joinedBefore && joinedAfter) inner.push(i);
  }
  const edges: number[] = [];
  const signs: number[] = [];
  for (const i of inner) {
    edges.push(cycles.fall[i] as number);
    signs.push(-1);
  }
  for (const i of inner) {
    edges.push(cycles.rise[i] as number);
    signs.push(1);
  }
  const used: number[] = [];
  for (let e = 0; e < edges.length; e++) {
    const edge = edges[e] as number;
    if (edge - k - 1 >= 0 && edge + k + 2 < n) used.push(e);
  }
  if (used.length < 50) return null;
  const bins = arange(-k, k + 1e-9, 1.0 / PHASES);
  const sums = new Float64Array(bins.length);
  const counts = new Float64Array(bins.length);
  for (const e of used) {
    const edge = edges[e] as number;
    const sign = signs[e] as number;
    const base = Math.floor(edge);
    for (let off = -k; off < k + 2; off++) {
      const pos = base + off;
      const tau = pos - edge;
      if (!(Math.abs(tau) <= k)) continue;
      const mid = interp(pos, tMid, vMid);
      const norm = 0.5 + (sign * ((xs[pos] as number) - mid)) / swing;
      const idx = Math.min(Math.max(roundHalfEven((tau + k) * PHASES), 0), bins.length - 1);
      sums[idx] = (sums[idx] as number) + norm;
      counts[idx] = (counts[idx] as number) + 1;
    }
  }
  const haveT: number[] = [];
  const haveS: number[] = [];
  for (let i = 0; i < bins.length; i++) {
    if ((counts[i] as number) > 0) {
      haveT.push(bins[i] as number);
      haveS.push((sums[i] as number) / (counts[i] as number));
    }
  }
  if (haveT.length < Math.floor(bins.length / 2)) return null;
  const ht = Float64Array.from(haveT);
  const hs = Float64Array.from(haveS);
  const s = Float64Array.from(bins, (b) => interp(b, ht, hs));
  s[0] = 0.0; // pin the ends: wholly before and after the edge
  s[s.length - 1] = 1.0;
  return tabulate(bins, s, k);
}

/** Q_phi(u) = integral to u of S(round(u' + phi) - phi) du', on a (phase, u) grid. */
function tabulate(tau: Float64Array, s: Float64Array, k: number): StepResponse {
  const umax = k + 1.0;
  const u = arange(-umax, umax + 1e-9, U_STEP);
  const nu = u.length;
  const q = new Float64Array(PHASES * nu);
  const f = new Float64Array(nu);
  for (let p = 0; p < PHASES; p++) {
    const phi = (p + 0.5) / PHASES;
    for (let i = 0; i < nu; i++) {
      const arg = Math.round((u[i] as number) + phi) - phi;
      f[i] = interp(arg, tau, s, tau.length, 0.0, 1.0);
    }
    let acc = 0;
    q[p * nu] = 0;
    for (let i = 1; i < nu; i++) {
      acc += 0.5 * ((f[i] as number) + (f[i - 1] as number)) * U_STEP;
      q[p * nu + i] = acc;
    }
  }
  return { halfWidth: k, tau, s, u, q };
}

/** Q at x on the phase's row (offset `row`), continued with slope 1 beyond the grid. */
function qAt(
  q: Float64Array,
  row: number,
  u0: number,
  umax: number,
  nu: number,
  x: number,
): number {
  const xc = Math.min(Math.max(x, u0), umax);
  const pos = (xc - u0) / U_STEP;
  const i = Math.min(Math.max(Math.floor(pos), 0), nu - 2);
  const frac = pos - i;
  const qa = q[row + i] as number;
  const qb = q[row + i + 1] as number;
  return qa + (qb - qa) * frac + Math.max(x - umax, 0.0);
}

/** Mean over the window [a, b) of the zero-order-held response to a unit step at beta. */
function windowMean(step: StepResponse, a: number, b: number, beta: number): number {
  const phase = Math.min(Math.max(Math.floor((beta % 1.0) * PHASES), 0), PHASES - 1);
  const u = step.u;
  const nu = u.length;
  const u0 = u[0] as number;
  const umax = u[nu - 1] as number;
  const row = phase * nu;
  return (
    (qAt(step.q, row, u0, umax, nu, b - beta) - qAt(step.q, row, u0, umax, nu, a - beta)) / (b - a)
  );
}

/**
 * Leak weights e[q * DS + i]: how much the step at flat boundary q + d (d = i - REACH + 1) leaks
 * into flat slot q's window average, beyond the ideal (1 for boundaries before the window, 0
 * after). `flatBounds` holds nb boundaries: every row's slots 0..15, then the last row's end.
 */
function leakWeights(
  step: StepResponse,
  flatBounds: Float64Array,
  nb: number,
  wa: Float64Array,
  wb: Float64Array,
  slots: number,
  e: Float64Array,
): void {
  for (let q = 0; q < slots; q++) {
    for (let i = 0; i < DS; i++) {
      const d = i - REACH + 1;
      const j = q + d;
      let v = 0;
      if (j >= 0 && j < nb) {
        const g = windowMean(step, wa[q] as number, wb[q] as number, flatBounds[j] as number);
        v = g - (d <= 0 ? 1.0 : 0.0);
      }
      e[q * DS + i] = v;
    }
  }
}

/** The largest leak over the first 50 cycles: is the correction worth running? */
export function worstLeak(step: StepResponse, cycles: CycleTable): number {
  const c = Math.min(50, cycles.count);
  if (c === 0) return 0;
  const slots = c * SLOTS_PER_CYCLE;
  const flat = new Float64Array(slots + 1);
  const wa = new Float64Array(slots);
  const wb = new Float64Array(slots);
  const bounds = new Float64Array(SLOTS_PER_CYCLE + 1);
  for (let i = 0; i < c; i++) {
    slotBounds(
      cycles.fall[i] as number,
      cycles.rise[i] as number,
      cycles.nextFall[i] as number,
      bounds,
    );
    flat.set(bounds.subarray(0, SLOTS_PER_CYCLE), i * SLOTS_PER_CYCLE);
    if (i === c - 1) flat[slots] = bounds[SLOTS_PER_CYCLE] as number;
    slotWindows(bounds, wa.subarray(i * SLOTS_PER_CYCLE), wb.subarray(i * SLOTS_PER_CYCLE));
  }
  const e = new Float64Array(slots * DS);
  leakWeights(step, flat, slots + 1, wa, wb, slots, e);
  let worst = 0;
  for (let i = 0; i < e.length; i++) worst = Math.max(worst, Math.abs(e[i] as number));
  return worst;
}

/** One cycle as the unmixing sees it. */
export interface RingingRow {
  bounds: Float64Array; // 17 slot boundaries, samples
  wa: Float64Array; // 16 window starts, samples
  wb: Float64Array; // 16 window ends, samples
  levels: Float64Array; // 16 window averages, full scale
  contiguous: boolean; // directly follows the row before it
  /** Leak weights of the row's slots (16 x DS), and how many slots of them are final. */
  leak: Float64Array;
  leakFinal: number;
}

/** Slots whose leak weights reach no boundary of the next row (k + REACH <= 15). */
const OWN_SLOTS = SLOTS_PER_CYCLE - REACH;

/**
 * Leak weights of slots [from, to) of `row` into row.leak. Boundary k + d of the row continues
 * into the neighbours as in the batch decoder's flat sequence: before 0 the previous row's last
 * boundaries, 16 the next row's start (or, with no next row, this row's end), beyond it the next
 * row's boundaries (or none).
 */
function rowLeak(
  step: StepResponse,
  prev: RingingRow | null,
  row: RingingRow,
  next: RingingRow | null,
  from: number,
  to: number,
): void {
  const S = SLOTS_PER_CYCLE;
  // windowMean and qAt written out here: no call returns a boxed number per weight
  const u = step.u;
  const nu = u.length;
  const u0 = u[0] as number;
  const umax = u[nu - 1] as number;
  const q = step.q;
  for (let k = from; k < to; k++) {
    const a = row.wa[k] as number;
    const b = row.wb[k] as number;
    for (let i = 0; i < DS; i++) {
      const d = i - REACH + 1;
      const j = k + d;
      let beta = NaN;
      if (j < 0) beta = prev ? (prev.bounds[S + j] as number) : NaN;
      else if (j < S) beta = row.bounds[j] as number;
      else if (j === S) beta = next ? (next.bounds[0] as number) : (row.bounds[S] as number);
      else beta = next ? (next.bounds[j - S] as number) : NaN;
      if (beta !== beta) {
        row.leak[k * DS + i] = 0; // no such boundary
        continue;
      }
      const phase = Math.min(Math.max(Math.floor((beta % 1.0) * PHASES), 0), PHASES - 1);
      const base = phase * nu;
      // Q at b - beta and at a - beta
      const xb = b - beta;
      const pb = (Math.min(Math.max(xb, u0), umax) - u0) / U_STEP;
      const ib = Math.min(Math.max(Math.floor(pb), 0), nu - 2);
      const qb0 = q[base + ib] as number;
      const qB = qb0 + ((q[base + ib + 1] as number) - qb0) * (pb - ib) + Math.max(xb - umax, 0.0);
      const xa = a - beta;
      const pa = (Math.min(Math.max(xa, u0), umax) - u0) / U_STEP;
      const ia = Math.min(Math.max(Math.floor(pa), 0), nu - 2);
      const qa0 = q[base + ia] as number;
      const qA = qa0 + ((q[base + ia + 1] as number) - qa0) * (pa - ia) + Math.max(xa - umax, 0.0);
      row.leak[k * DS + i] = (qB - qA) / (b - a) - (d <= 0 ? 1.0 : 0.0);
    }
  }
}

/**
 * Unmixes one cycle's window averages m = L + sum_d E_d (L_{k+d} - L_{k+d-1}), with the cycle
 * before and after it as context (what the three fixed-point steps can reach: the result is the
 * same as over the whole recording). Across a gap the neighbour's steps count as zero. Each
 * row's leak weights are computed once (the last REACH slots again when the next row is known).
 * All scratch is allocated once.
 */
export class RingingCorrector {
  private readonly m = new Float64Array(LOCAL_ROWS * SLOTS_PER_CYCLE);
  private readonly est = new Float64Array(LOCAL_ROWS * SLOTS_PER_CYCLE);
  private readonly delta = new Float64Array(LOCAL_ROWS * SLOTS_PER_CYCLE);
  private readonly stepOk = new Uint8Array(LOCAL_ROWS * SLOTS_PER_CYCLE);
  private readonly e = new Float64Array(LOCAL_ROWS * SLOTS_PER_CYCLE * DS);

  constructor(private readonly step: StepResponse) {}

  /** A new row's own leak weights (it has no next row yet). */
  private begin(prev: RingingRow | null, row: RingingRow): void {
    rowLeak(this.step, prev, row, null, 0, SLOTS_PER_CYCLE);
    row.leakFinal = OWN_SLOTS;
  }

  /** Row `row` of the local sequence. */
  private place(index: number, row: RingingRow, first: boolean): void {
    const S = SLOTS_PER_CYCLE;
    const o = index * S;
    this.m.set(row.levels, o);
    this.e.set(row.leak, o * DS);
    this.stepOk.fill(1, o, o + S);
    this.stepOk[o] = !first && row.contiguous ? 1 : 0;
  }

  /** The unmixed levels of `cur` into out (16). `prev` must be the row made just before. */
  unmix(
    prev: RingingRow | null,
    cur: RingingRow,
    next: RingingRow | null,
    out: Float64Array,
  ): void {
    const S = SLOTS_PER_CYCLE;
    if (cur.leakFinal < OWN_SLOTS) this.begin(prev, cur);
    if (next) {
      rowLeak(this.step, prev, cur, next, OWN_SLOTS, S);
      cur.leakFinal = S;
      this.begin(cur, next);
    }
    let rows = 0;
    if (prev) this.place(rows++, prev, true);
    const curRow = rows;
    this.place(rows++, cur, prev === null);
    if (next) this.place(rows++, next, false);
    const slots = rows * S;
    const m = this.m;
    const est = this.est;
    const delta = this.delta;
    const e = this.e;
    const stepOk = this.stepOk;
    for (let q = 0; q < slots; q++) est[q] = m[q] as number;
    for (let it = 0; it < ITERATIONS; it++) {
      delta[0] = 0;
      for (let q = 1; q < slots; q++) {
        delta[q] = stepOk[q] ? (est[q] as number) - (est[q - 1] as number) : 0;
      }
      for (let q = 0; q < slots; q++) {
        let corr = 0;
        for (let i = 0; i < DS; i++) {
          const j = q + i - REACH + 1;
          if (j >= 0 && j < slots) corr += (e[q * DS + i] as number) * (delta[j] as number);
        }
        // est is read above only through delta, so it can be overwritten in place
        est[q] = (m[q] as number) - corr;
      }
    }
    for (let k = 0; k < S; k++) out[k] = est[curRow * S + k] as number;
  }
}
