/**
 * What a recording is, learnt from a stretch of it: channels, polarities, rate, coupling and
 * ringing (Python twin: server/accmocap/decode/analysis.py). Runs once per analysis window and
 * may allocate.
 *
 * DESIGN.md section 1: channels may be swapped or inverted. The sync is the channel with
 * half-wave antisymmetry. Its own shape cannot say which edge starts slot 0 once it may be
 * inverted; the reference slot can, being the one level that never moves (startEdge.ts). The
 * data channel's polarity cannot be told from the signal alone: it follows a board profile where
 * one is given and can tell (the reference above or below zero g), else the sync's polarity (one
 * codec path inverts both channels or neither). No voltage of any board is assumed.
 */
import { referenceOffsetG, tellsPolarity, type BoardProfile } from './boardProfile';
import { InverseCoupling, foldSync, identifyCoupling, type Coupling } from './coupling';
import { slotBounds, type CycleTable } from './cycles';
import { MIN_SWING_FS } from './edges';
import { DecodeError, MESSAGES } from './errors';
import {
  MAX_SAMPLES_PER_SLOT,
  MIN_LEAK,
  RingingCorrector,
  measureStepResponse,
  worstLeak,
  type RingingRow,
  type StepResponse,
} from './ringing';
import {
  CYCLE_HZ_TOLERANCE,
  NOMINAL_CYCLE_HZ,
  REFERENCE_SLOT,
  SENSORS,
  SLOTS_PER_CYCLE,
  SYNC_CHANNEL,
} from './signal';
import { slotLevels, slotWindows } from './slots';
import {
  decideStartEdge,
  measureEvidence,
  mergeEvidence,
  type EdgeEvidence,
  type StartEdge,
} from './startEdge';
import { interp, medianInPlace } from './stats';
import { findCycles, fundamentalHz2, halfWaveAntisymmetry, syncSwing } from './sync';
import { tuning } from './tuning';

/** Seconds of audio the analysis looks at. */
export const ANALYSIS_S = tuning('analysis', 'analysis_s');
/** Of which this much tells which channel is the sync. */
const CHANNELS_S = tuning('analysis', 'channels_s');
/** Complete cycles the analysis needs. */
export const MIN_CYCLES = tuning('analysis', 'min_cycles');
/** Both channels quieter than this (-80 dBFS rms): nothing is plugged in. */
export const SILENT_RMS_FS = tuning('analysis', 'silent_rms_fs');
/** A sync channel correlates with itself half a cycle later below this. */
const SYNC_ANTISYMMETRY = tuning('analysis', 'sync_antisymmetry');
/** With a board profile: how much better the chosen reading must fit |a| = 1 than the next. */
const PROFILE_CONTRAST = tuning('analysis', 'profile_contrast');
/** The profile's scale is searched within a factor of four either way of the sync's suggestion. */
const SCALE_RANGE = tuning('analysis', 'profile_scale_range');
const SCALE_STEPS = tuning('analysis', 'profile_scale_steps');
const PROFILE_SCALES = Float64Array.from({ length: SCALE_STEPS }, (_, i) =>
  Math.pow(SCALE_RANGE, (2 * i) / (SCALE_STEPS - 1) - 1),
);

export interface Analysis {
  sampleRateHz: number; // Hz
  syncChannel: number; // 0 left, 1 right
  dataChannel: number;
  syncSign: number; // +1, or -1 when the sync arrived inverted
  dataSign: number; // +1, or -1 when the multiplexer channel arrived inverted
  coupling: Coupling;
  cycleHz: number; // Hz, median over the analysed stretch
  periodSamples: number; // samples per cycle, fs / cycleHz
  syncSwingFs: number; // full scale, size of one sync edge
  step: StepResponse | null; // the path's ringing, when it reaches the slot windows
  swapped: boolean;
  notes: string[];
  startEdge: StartEdge; // how the start edge was told, and how surely
  dataPolarityFrom: 'sync polarity' | 'board profile';
}

/**
 * The start edge could not be told from this window (nothing moved, the noise did not tell, no
 * board profile decided it): the evidence so far, for the next window to add to.
 */
export class UncertainStartEdge extends DecodeError {
  constructor(
    message: string,
    readonly evidence: EdgeEvidence,
  ) {
    super(message, 'uncertain');
  }
}

function rms(x: Float32Array, n: number): number {
  let s = 0;
  for (let i = 0; i < n; i++) s += (x[i] as number) * (x[i] as number);
  return n > 0 ? Math.sqrt(s / n) : 0;
}

/** Restored data levels of every cycle: (c x 16) levels and window centres, which cycles follow
 * the one before, ringing undone where measured (a property of the transitions, whatever the
 * slots mean). */
function cycleLevels(
  data: Float32Array,
  n: number,
  cycles: CycleTable,
  coupling: Coupling,
  fs: number,
  step: StepResponse | null,
): { levels: Float64Array; centers: Float64Array; contiguous: Uint8Array } {
  const inverse = new InverseCoupling(coupling, fs);
  const x = new Float64Array(n);
  for (let i = 0; i < n; i++) x[i] = inverse.step(data[i] as number);
  const S = SLOTS_PER_CYCLE;
  const c = cycles.count;
  const levels = new Float64Array(c * S);
  const centers = new Float64Array(c * S);
  const contiguous = new Uint8Array(c);
  const rows: RingingRow[] = [];
  for (let i = 0; i < c; i++) {
    const bounds = new Float64Array(S + 1);
    const wa = new Float64Array(S);
    const wb = new Float64Array(S);
    slotBounds(
      cycles.fall[i] as number,
      cycles.rise[i] as number,
      cycles.nextFall[i] as number,
      bounds,
    );
    slotWindows(bounds, wa, wb);
    const lv = levels.subarray(i * S, (i + 1) * S);
    slotLevels(x, -1, wa, wb, lv, centers.subarray(i * S, (i + 1) * S));
    contiguous[i] =
      i > 0 && Math.abs((cycles.fall[i] as number) - (cycles.nextFall[i - 1] as number)) < 1.0
        ? 1
        : 0;
    if (step !== null) {
      rows.push({
        bounds,
        wa,
        wb,
        levels: Float64Array.from(lv),
        contiguous: contiguous[i] === 1,
        leak: new Float64Array(S * 2 * 3),
        leakFinal: 0,
      });
    }
  }
  if (step !== null) {
    const corrector = new RingingCorrector(step);
    for (let i = 0; i < c; i++) {
      corrector.unmix(
        i > 0 ? (rows[i - 1] as RingingRow) : null,
        rows[i] as RingingRow,
        i + 1 < c ? (rows[i + 1] as RingingRow) : null,
        levels.subarray(i * S, (i + 1) * S),
      );
    }
  }
  return { levels, centers, contiguous };
}

/**
 * How far the readings are from |a| = 1 g if `refSlot` is the reference and the data channel has
 * polarity `sign`, on the board profile's own scale: zero g sits referenceOffsetG above the
 * reference; the scale is left free within a factor of four of what the sync's swing suggests
 * (sound cards put different gains on the two channels).
 */
function profileMisfit(
  levels: Float64Array,
  centers: Float64Array,
  c: number,
  refSlot: number,
  sign: number,
  board: BoardProfile,
  syncHalfSwingFs: number,
): number {
  const S = SLOTS_PER_CYCLE;
  const gFs = (board.sensor_volts_per_g / (board.supply_volts / 2)) * syncHalfSwingFs;
  const zeroG = referenceOffsetG(board);
  const pairs: [number, number][] = [];
  for (let i = 0; i < c; i++)
    pairs.push([centers[i * S + refSlot] as number, levels[i * S + refSlot] as number]);
  pairs.sort((a, b) => a[0] - b[0]);
  const tRef = Float64Array.from(pairs, (p) => p[0]);
  const rRef = Float64Array.from(pairs, (p) => p[1]);
  // slot 0 follows the reference: with the reference at position 7 (the sync inverted) the
  // slots run 8..15 then 0..6 of the rows cut on the received falling edges
  const dataSlots: number[] = [];
  for (let j = 0; j < S - 1; j++) dataSlots.push((refSlot + 1 + j) % S);
  const v = new Float64Array(c * dataSlots.length);
  for (let i = 0; i < c; i++) {
    dataSlots.forEach((k, j) => {
      const base = interp(centers[i * S + k] as number, tRef, rRef);
      v[i * dataSlots.length + j] = sign * ((levels[i * S + k] as number) - base);
    });
  }
  // each sensor's median over the cycles, averaged over the sensors (a wrong start edge may fit
  // three of a still pose's five triples by chance; see the Python twin)
  const misfit = new Float64Array(c);
  let best = Infinity;
  for (const f of PROFILE_SCALES) {
    const scale = gFs * f;
    let sum = 0;
    for (let s = 0; s < SENSORS; s++) {
      for (let i = 0; i < c; i++) {
        const o = i * dataSlots.length + 3 * s;
        const ax = (v[o] as number) / scale - zeroG;
        const ay = (v[o + 1] as number) / scale - zeroG;
        const az = (v[o + 2] as number) / scale - zeroG;
        misfit[i] = Math.abs(Math.sqrt(ax * ax + ay * ay + az * az) - 1.0);
      }
      sum += medianInPlace(misfit);
    }
    best = Math.min(best, sum / SENSORS);
  }
  return best;
}

/**
 * Learn the recording from `n` samples of its two channels (full scale). `board`: an optional
 * board profile; `prior`: the start-edge evidence of earlier windows that could not tell (the
 * live decoder's "move a limb to lock"). Throws UncertainStartEdge when still too still to tell.
 */
export function analyse(
  left: Float32Array,
  right: Float32Array,
  n: number,
  fs: number,
  board: BoardProfile | null = null,
  prior: EdgeEvidence | null = null,
): Analysis {
  const channels = [left, right] as const;
  const level = [rms(left, n), rms(right, n)];
  if (level.every((r) => r < SILENT_RMS_FS)) throw new DecodeError(MESSAGES.silent, 'no-signal');
  const score = [0, 0];
  const head = Math.min(n, Math.trunc(CHANNELS_S * fs));
  const f0s = fundamentalHz2(left, right, head, fs);
  for (let ch = 0; ch < 2; ch++) {
    const x = channels[ch] as Float32Array;
    const f0 = f0s[ch] ?? null;
    if (f0 !== null && (level[ch] as number) >= SILENT_RMS_FS) {
      score[ch] = halfWaveAntisymmetry(x, head, fs / f0 / 2);
    }
  }
  const syncCh = (score[1] as number) < (score[0] as number) ? 1 : 0;
  if ((score[syncCh] as number) > SYNC_ANTISYMMETRY)
    throw new DecodeError(MESSAGES.noSync, 'no-sync');
  const dataCh = 1 - syncCh;
  if ((level[dataCh] as number) < SILENT_RMS_FS)
    throw new DecodeError(MESSAGES.noData, 'no-signal');
  const sync = channels[syncCh] as Float32Array;
  const data = channels[dataCh] as Float32Array;
  const swing = syncSwing(sync, n);
  if (swing < MIN_SWING_FS) throw new DecodeError(MESSAGES.weakSync, 'weak');
  const notes: string[] = [];
  if (syncCh !== SYNC_CHANNEL) {
    notes.push('the channels arrived swapped (sync on the left); decoded as swapped');
  }

  let cycles = findCycles(
    sync,
    swing,
    Math.max(2, Math.trunc((fs / NOMINAL_CYCLE_HZ / 8) * 0.8)),
    n,
  );
  if (cycles.count === 0) throw new DecodeError(MESSAGES.noSync, 'no-sync');
  if (cycles.count < MIN_CYCLES) {
    throw new DecodeError(MESSAGES.irregular(cycles.count, n / fs), 'no-sync');
  }
  const periods = new Float64Array(cycles.count);
  for (let i = 0; i < cycles.count; i++)
    periods[i] = (cycles.nextFall[i] as number) - (cycles.fall[i] as number);
  const period = medianInPlace(periods);
  const cycleHz = fs / period;
  const lo = 1 - 2 * CYCLE_HZ_TOLERANCE;
  const hi = 1 + 2 * CYCLE_HZ_TOLERANCE;
  if (!(lo * NOMINAL_CYCLE_HZ <= cycleHz && cycleHz <= hi * NOMINAL_CYCLE_HZ)) {
    throw new DecodeError(MESSAGES.wrongRate(cycleHz, NOMINAL_CYCLE_HZ), 'no-sync');
  }
  const coupling = identifyCoupling(foldSync(sync, n, cycles), cycleHz);

  // The anti-aliasing filter's ringing, from the restored sync (needed at low rates only).
  let step: StepResponse | null = null;
  if (period / SLOTS_PER_CYCLE < MAX_SAMPLES_PER_SLOT) {
    const inverse = new InverseCoupling(coupling, fs);
    const restored = new Float64Array(n);
    for (let i = 0; i < n; i++) restored[i] = inverse.step(sync[i] as number);
    const ringCycles = findCycles(sync, swing, Math.max(2, Math.trunc(period / 10)), n);
    const halfWidth = Math.trunc(Math.min(48, (0.35 * period) / 2));
    step = measureStepResponse(restored, n, ringCycles, halfWidth);
    if (step !== null && worstLeak(step, ringCycles) < MIN_LEAK) step = null;
  }

  // Which edge starts the cycle: the reference is the level that never moves (startEdge.ts).
  const guess = fs / NOMINAL_CYCLE_HZ;
  const levelCycles = findCycles(
    sync,
    swing,
    Math.max(2, Math.trunc(((0.25 * guess) / 2) * 0.8)),
    n,
  );
  const c = levelCycles.count;
  const { levels, centers, contiguous } = cycleLevels(data, n, levelCycles, coupling, fs, step);
  let evidence = measureEvidence(levels, centers, contiguous, c, period / SLOTS_PER_CYCLE);
  if (prior !== null) evidence = mergeEvidence(prior, evidence);
  let edge = decideStartEdge(evidence);
  const halfSwing = coupling.syncAmplitudeFs;
  const ref = REFERENCE_SLOT;
  const other = (ref + SLOTS_PER_CYCLE / 2) % SLOTS_PER_CYCLE;
  if (edge.syncSign === null && board !== null) {
    const fits: { syncSign: number; misfit: number }[] = [];
    for (const sSync of [1.0, -1.0]) {
      for (const sData of [1.0, -1.0]) {
        const refSlot = sSync > 0 ? ref : other;
        const misfit = profileMisfit(levels, centers, c, refSlot, sData, board, halfSwing);
        fits.push({ syncSign: sSync, misfit });
      }
    }
    const best = fits.reduce((a, b) => (b.misfit < a.misfit ? b : a));
    const rival = Math.min(
      ...fits.filter((f) => f.syncSign !== best.syncSign).map((f) => f.misfit),
    );
    if (rival >= PROFILE_CONTRAST * best.misfit) {
      edge = { ...edge, syncSign: best.syncSign, decidedBy: 'board profile' };
    }
  }
  if (edge.syncSign === null) {
    throw new UncertainStartEdge(
      board === null ? MESSAGES.stillStart : MESSAGES.stillStartWithBoard,
      evidence,
    );
  }
  const syncSign = edge.syncSign;

  // The data polarity: from the board where it can tell, else the sync's.
  let dataSign = syncSign;
  let dataPolarityFrom: Analysis['dataPolarityFrom'] = 'sync polarity';
  if (board !== null && tellsPolarity(board)) {
    const refSlot = syncSign > 0 ? ref : other;
    const plus = profileMisfit(levels, centers, c, refSlot, 1, board, halfSwing);
    const minus = profileMisfit(levels, centers, c, refSlot, -1, board, halfSwing);
    const bestSign = minus < plus ? -1 : 1;
    const [fit, rival] = bestSign > 0 ? [plus, minus] : [minus, plus];
    if (rival >= PROFILE_CONTRAST * fit) {
      dataSign = bestSign;
      dataPolarityFrom = 'board profile';
      notes.push(`|a| misfit on the board profile's scale: ${fit.toFixed(3)} g`);
    } else {
      notes.push(
        'the board profile did not tell the data polarity (readings far from 1 g either ' +
          "way: is it the profile of this board?); took the sync's",
      );
    }
  }
  if (syncSign < 0) notes.push('the sync arrived inverted; cycles start on its rising edges');
  if (dataSign < 0) notes.push('the multiplexer channel arrived inverted; decoded as inverted');
  if (dataPolarityFrom === 'sync polarity') {
    notes.push(
      "data polarity taken as the sync's (give the board profile with --board to decide " +
        'it from the board)',
    );
  }
  if (edge.decidedBy === 'noise') {
    notes.push(
      "the start edge was told from the sensors' noise alone (nothing moved): move a limb " +
        'for a second at the start of the take to be sure',
    );
  }
  return {
    sampleRateHz: fs,
    syncChannel: syncCh,
    dataChannel: dataCh,
    syncSign,
    dataSign,
    coupling,
    cycleHz,
    periodSamples: fs / cycleHz,
    syncSwingFs: swing,
    step,
    swapped: syncCh !== SYNC_CHANNEL,
    notes,
    startEdge: edge,
    dataPolarityFrom,
  };
}
