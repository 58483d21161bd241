/**
 * Which sync edge starts the cycle, from the signal alone (DESIGN.md section 1). Python twin:
 * server/accmocap/decode/start_edge.py (the demux.decode vectors hold the two to one answer).
 *
 * Cut on the sync's falling edges as it arrived, the reference is at position 15 (the sync came
 * as it left the board) or at position 7 (it came inverted). The reference is the one level
 * that never moves on any board, so of the two it is the one that moves least while the sensors
 * move (the slow spread of its restored level) and the quieter from cycle to cycle (a sensor's
 * own noise is never on it). Too little of both: "uncertain", and the caller asks a board
 * profile or refuses; it never guesses. Runs once per analysis window and may allocate.
 */
import { REFERENCE_SLOT, SLOTS_PER_CYCLE } from './signal';
import { percentileSorted } from './stats';
import { tuning } from './tuning';

/** The reference's position when the sync came as it left the board, and when inverted. */
export const POSITION_A = REFERENCE_SLOT;
export const POSITION_B = (REFERENCE_SLOT + SLOTS_PER_CYCLE / 2) % SLOTS_PER_CYCLE;
/** The moving candidate's slow spread must be this many times the still one's. */
const MOTION_RATIO = tuning('start_edge', 'motion_ratio');
/** ... and this share of the largest slot's spread (leaks must not pass for motion). */
const MOTION_SHARE = tuning('start_edge', 'motion_share');
/** ... and this many times its own rms noise (else it is noise, and counts as that). */
const MOTION_OVER_NOISE = tuning('start_edge', 'motion_over_noise');
/** Noise ratio needed: six times its scatter (about 1/sqrt(cycles) in log), at least 1.5. */
const NOISE_SIGMAS = tuning('start_edge', 'noise_sigmas');
const NOISE_MIN_LOG = Math.log(tuning('start_edge', 'noise_min_ratio'));
/** Below this slot length (samples) the noise is not asked (ringing beside big steps). */
const NOISE_MIN_SAMPLES_PER_SLOT = tuning('start_edge', 'noise_min_samples_per_slot');
const SPREAD_FROM = tuning('start_edge', 'spread_from');
const SPREAD_TO = tuning('start_edge', 'spread_to');
const MIN_RUN_CYCLES = tuning('start_edge', 'min_run_cycles');
const TINY = tuning('start_edge', 'tiny_fs');

/** What the recording says about the reference's position, pooled over windows. */
export interface EdgeEvidence {
  spreadAFs: number; // slow spread of position A's level in the most telling window, FS
  spreadBFs: number;
  spreadMaxFs: number; // the largest spread of any position in that window
  noiseASq: number; // sum of squared second differences of position A's level, FS^2
  noiseBSq: number;
  noiseN: number; // second differences summed
  cycles: number;
  windows: number;
}

export function emptyEvidence(): EdgeEvidence {
  return {
    spreadAFs: 0,
    spreadBFs: 0,
    spreadMaxFs: 0,
    noiseASq: 0,
    noiseBSq: 0,
    noiseN: 0,
    cycles: 0,
    windows: 0,
  };
}

/** ln(spread B / spread A): > 0 when A (15) is the steadier. */
export function motionLog(e: EdgeEvidence): number {
  return Math.log((e.spreadBFs + TINY) / (e.spreadAFs + TINY));
}

function motionShare(e: EdgeEvidence): number {
  return Math.max(e.spreadAFs, e.spreadBFs) / (e.spreadMaxFs + TINY);
}

/** ln(rms noise B / rms noise A): > 0 when A is the quieter. */
export function noiseLog(e: EdgeEvidence): number {
  return 0.5 * Math.log((e.noiseBSq + TINY) / (e.noiseASq + TINY));
}

function noiseThreshold(e: EdgeEvidence): number {
  return Math.max(NOISE_MIN_LOG, NOISE_SIGMAS / Math.sqrt(Math.max(e.noiseN, 1)));
}

function noiseRmsFs(e: EdgeEvidence, positionA: boolean): number {
  const sq = positionA ? e.noiseASq : e.noiseBSq;
  return Math.sqrt(sq / Math.max(e.noiseN, 1) / 6.0);
}

export function motionScore(e: EdgeEvidence): number {
  if (motionShare(e) < MOTION_SHARE) return 0;
  const movingA = e.spreadAFs > e.spreadBFs;
  const moving = Math.max(e.spreadAFs, e.spreadBFs);
  if (e.noiseN > 0 && moving < MOTION_OVER_NOISE * noiseRmsFs(e, movingA)) return 0;
  return Math.abs(motionLog(e)) / Math.log(MOTION_RATIO);
}

export function noiseScore(e: EdgeEvidence): number {
  return e.noiseN > 0 ? Math.abs(noiseLog(e)) / noiseThreshold(e) : 0;
}

/** Pooled: the motion of whichever window tells more, the noise of both. */
export function mergeEvidence(a: EdgeEvidence, b: EdgeEvidence): EdgeEvidence {
  const best = motionScore(a) >= motionScore(b) ? a : b;
  return {
    spreadAFs: best.spreadAFs,
    spreadBFs: best.spreadBFs,
    spreadMaxFs: best.spreadMaxFs,
    noiseASq: a.noiseASq + b.noiseASq,
    noiseBSq: a.noiseBSq + b.noiseBSq,
    noiseN: a.noiseN + b.noiseN,
    cycles: a.cycles + b.cycles,
    windows: a.windows + b.windows,
  };
}

/** Least squares c0 + c1 u + c2 u^2 through (u, y), by the 3 x 3 normal equations. */
function quadraticResiduals(u: Float64Array, y: Float64Array, out: Float64Array): void {
  const n = u.length;
  const s = new Float64Array(5); // sums of u^0 .. u^4
  const r = new Float64Array(3); // sums of y u^0 .. y u^2
  for (let i = 0; i < n; i++) {
    const ui = u[i] as number;
    const yi = y[i] as number;
    let p = 1;
    for (let k = 0; k < 5; k++) {
      s[k] = (s[k] as number) + p;
      if (k < 3) r[k] = (r[k] as number) + yi * p;
      p *= ui;
    }
  }
  // Gaussian elimination with partial pivoting on [[s0 s1 s2], [s1 s2 s3], [s2 s3 s4]]
  const m = [
    [s[0] as number, s[1] as number, s[2] as number, r[0] as number],
    [s[1] as number, s[2] as number, s[3] as number, r[1] as number],
    [s[2] as number, s[3] as number, s[4] as number, r[2] as number],
  ];
  for (let c = 0; c < 3; c++) {
    let piv = c;
    for (let k = c + 1; k < 3; k++) {
      if (Math.abs((m[k] as number[])[c] as number) > Math.abs((m[piv] as number[])[c] as number))
        piv = k;
    }
    const tmp = m[c] as number[];
    m[c] = m[piv] as number[];
    m[piv] = tmp;
    const rowC = m[c] as number[];
    const d = rowC[c] as number;
    if (d === 0) continue;
    for (let k = 0; k < 3; k++) {
      if (k === c) continue;
      const rowK = m[k] as number[];
      const f = (rowK[c] as number) / d;
      for (let j = c; j < 4; j++) rowK[j] = (rowK[j] as number) - f * (rowC[j] as number);
    }
  }
  const coef = m.map((row, k) => {
    const d = row[k] as number;
    return d === 0 ? 0 : (row[3] as number) / d;
  });
  for (let i = 0; i < n; i++) {
    const ui = u[i] as number;
    out[i] =
      (y[i] as number) -
      ((coef[0] as number) + (coef[1] as number) * ui + (coef[2] as number) * ui * ui);
  }
}

/**
 * Evidence from one window: (c x 16) restored slot levels of cycles cut on the sync's falling
 * edges as it arrived, their window centres (samples), which cycles follow the one before
 * without a gap, and the slot length (samples).
 */
export function measureEvidence(
  levels: Float64Array,
  centers: Float64Array,
  contiguous: Uint8Array,
  c: number,
  samplesPerSlot: number,
): EdgeEvidence {
  const S = SLOTS_PER_CYCLE;
  if (c < 8) return emptyEvidence();
  // a quadratic out of every run of contiguous cycles (a gap resets the integrators)
  const resid: number[][] = Array.from({ length: S }, () => []);
  let lo = 0;
  while (lo < c) {
    let hi = lo + 1;
    while (hi < c && contiguous[hi]) hi++;
    const len = hi - lo;
    if (len >= MIN_RUN_CYCLES) {
      const t0 = centers[lo * S] as number;
      const scale = Math.max((centers[(hi - 1) * S + S - 1] as number) - t0, 1.0);
      const u = new Float64Array(len);
      const y = new Float64Array(len);
      const r = new Float64Array(len);
      for (let k = 0; k < S; k++) {
        for (let i = 0; i < len; i++) {
          u[i] = ((centers[(lo + i) * S + k] as number) - t0) / scale;
          y[i] = levels[(lo + i) * S + k] as number;
        }
        quadraticResiduals(u, y, r);
        const col = resid[k] as number[];
        for (let i = 0; i < len; i++) col.push(r[i] as number);
      }
    }
    lo = hi;
  }
  if ((resid[0] as number[]).length === 0) return emptyEvidence();
  const spreads = new Float64Array(S);
  for (let k = 0; k < S; k++) {
    const sorted = Float64Array.from(resid[k] as number[]).sort();
    spreads[k] = percentileSorted(sorted, SPREAD_TO) - percentileSorted(sorted, SPREAD_FROM);
  }
  let spreadMax = 0;
  for (let k = 0; k < S; k++) spreadMax = Math.max(spreadMax, spreads[k] as number);
  let noiseASq = 0;
  let noiseBSq = 0;
  let noiseN = 0;
  if (samplesPerSlot >= NOISE_MIN_SAMPLES_PER_SLOT) {
    for (let i = 1; i < c - 1; i++) {
      if (!contiguous[i] || !contiguous[i + 1]) continue;
      const dA =
        (levels[(i + 1) * S + POSITION_A] as number) -
        2 * (levels[i * S + POSITION_A] as number) +
        (levels[(i - 1) * S + POSITION_A] as number);
      const dB =
        (levels[(i + 1) * S + POSITION_B] as number) -
        2 * (levels[i * S + POSITION_B] as number) +
        (levels[(i - 1) * S + POSITION_B] as number);
      noiseASq += dA * dA;
      noiseBSq += dB * dB;
      noiseN++;
    }
  }
  return {
    spreadAFs: spreads[POSITION_A] as number,
    spreadBFs: spreads[POSITION_B] as number,
    spreadMaxFs: spreadMax,
    noiseASq,
    noiseBSq,
    noiseN,
    cycles: c,
    windows: 1,
  };
}

export type StartEdgeEvidence = 'motion' | 'noise' | 'board profile' | 'uncertain';

export interface StartEdge {
  syncSign: number | null; // +1: cycles start on falling edges as received; null: uncertain
  decidedBy: StartEdgeEvidence;
  confidence: number; // how far past its threshold the deciding evidence is (>= 1: decided)
  evidence: EdgeEvidence;
}

/** Motion first (the invariant itself), then noise; a strong contrary voice vetoes. */
export function decideStartEdge(e: EdgeEvidence): StartEdge {
  const mSign = motionLog(e) > 0 ? 1 : -1;
  const nSign = noiseLog(e) > 0 ? 1 : -1;
  const ms = motionScore(e);
  const ns = noiseScore(e);
  const confidence = Math.max(ms, ns);
  if (ms >= 1 && !(ns >= 1 && nSign !== mSign)) {
    return { syncSign: mSign, decidedBy: 'motion', confidence, evidence: e };
  }
  if (ns >= 1 && !(ms >= 0.5 && mSign !== nSign)) {
    return { syncSign: nSign, decidedBy: 'noise', confidence, evidence: e };
  }
  return { syncSign: null, decidedBy: 'uncertain', confidence, evidence: e };
}
