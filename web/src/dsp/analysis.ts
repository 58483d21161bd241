/**
 * What a recording is, learnt from a stretch of it: channels, polarities, rate, coupling and
 * ringing (Python twin: server/accmocap/decode/analysis.py). Runs once per analysis window and
 * may allocate.
 *
 * DESIGN.md section 1: channels may be swapped or inverted. The sync is the channel with
 * half-wave antisymmetry. Its own shape cannot say which edge starts slot 0 once it may be
 * inverted; the reference slot can, being the one level that never moves. The data channel's
 * polarity follows from the board: its reference sits below the sensors' zero-g level.
 */
import { InverseCoupling, foldSync, identifyCoupling, type Coupling } from './coupling';
import { slotBounds, type CycleTable } from './cycles';
import { MIN_SWING_FS } from './edges';
import { DecodeError, MESSAGES } from './errors';
import {
  MAX_SAMPLES_PER_SLOT,
  MIN_LEAK,
  measureStepResponse,
  worstLeak,
  type StepResponse,
} from './ringing';
import {
  BOARD,
  CYCLE_HZ_TOLERANCE,
  NOMINAL_CYCLE_HZ,
  REFERENCE_SLOT,
  SENSORS,
  SENSOR_VOLTS_PER_G,
  SLOTS_PER_CYCLE,
  SYNC_CHANNEL,
} from './signal';
import { slotLevels, slotWindows } from './slots';
import { interp, medianInPlace } from './stats';
import { findCycles, fundamentalHz2, halfWaveAntisymmetry, syncSwing } from './sync';

/** Seconds of audio the analysis looks at. */
export const ANALYSIS_S = 6.0;
/** Of which this much tells which channel is the sync. */
const CHANNELS_S = 1.5;
/** Complete cycles the analysis needs. */
export const MIN_CYCLES = 20;
/** Both channels quieter than this (-80 dBFS rms): nothing is plugged in. */
export const SILENT_RMS_FS = 1e-4;
/** A sync channel correlates with itself half a cycle later below this. */
const SYNC_ANTISYMMETRY = -0.7;
/** How much better the chosen polarity must fit |a| = 1 than the next. */
const REFERENCE_CONTRAST = 2.0;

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
}

function rms(x: Float32Array, n: number): number {
  let s = 0;
  for (let i = 0; i < n; i++) s += (x[i] as number) * (x[i] as number);
  return n > 0 ? Math.sqrt(s / n) : 0;
}

/** Restored data levels of every cycle: (c x 16) levels and window centres. */
function cycleLevels(
  data: Float32Array,
  n: number,
  cycles: CycleTable,
  coupling: Coupling,
  fs: number,
): { levels: Float64Array; centers: Float64Array } {
  const inverse = new InverseCoupling(coupling, fs);
  const x = new Float64Array(n);
  for (let i = 0; i < n; i++) x[i] = inverse.step(data[i] as number);
  const S = SLOTS_PER_CYCLE;
  const levels = new Float64Array(cycles.count * S);
  const centers = new Float64Array(cycles.count * S);
  const bounds = new Float64Array(S + 1);
  const wa = new Float64Array(S);
  const wb = new Float64Array(S);
  for (let i = 0; i < cycles.count; i++) {
    slotBounds(
      cycles.fall[i] as number,
      cycles.rise[i] as number,
      cycles.nextFall[i] as number,
      bounds,
    );
    slotWindows(bounds, wa, wb);
    slotLevels(
      x,
      -1,
      wa,
      wb,
      levels.subarray(i * S, (i + 1) * S),
      centers.subarray(i * S, (i + 1) * S),
    );
  }
  return { levels, centers };
}

/**
 * How far the readings are from |a| = 1 g if `refSlot` is the reference and the data channel has
 * polarity `sign`. The board fixes the scales (shared/signal.json): the MSB swings from 0 V to
 * the supply, a sensor gives SENSOR_VOLTS_PER_G, and zero g sits (zero_g - reference) above the
 * reference; so with the sync's swing as the ruler every sensor's triple has a length near 1 g.
 */
function sphereMisfit(
  levels: Float64Array,
  centers: Float64Array,
  c: number,
  refSlot: number,
  sign: number,
  syncHalfSwingFs: number,
): number {
  const S = SLOTS_PER_CYCLE;
  const gFs = (SENSOR_VOLTS_PER_G / (BOARD.supplyVolts / 2)) * syncHalfSwingFs;
  const zeroG = (BOARD.zeroGVolts - BOARD.referenceVolts) / SENSOR_VOLTS_PER_G;
  const pairs: [number, number][] = [];
  for (let i = 0; i < c; i++)
    pairs.push([centers[i * S + refSlot] as number, levels[i * S + refSlot] as number]);
  pairs.sort((a, b) => a[0] - b[0]);
  const tRef = Float64Array.from(pairs, (p) => p[0]);
  const rRef = Float64Array.from(pairs, (p) => p[1]);
  const dataSlots: number[] = [];
  for (let k = 0; k < S; k++) if (k !== refSlot) dataSlots.push(k);
  const misfit = new Float64Array(c * SENSORS);
  const v = new Float64Array(dataSlots.length);
  for (let i = 0; i < c; i++) {
    dataSlots.forEach((k, j) => {
      const base = interp(centers[i * S + k] as number, tRef, rRef);
      v[j] = (sign * ((levels[i * S + k] as number) - base)) / gFs;
    });
    for (let s = 0; s < SENSORS; s++) {
      const ax = (v[3 * s] as number) - zeroG;
      const ay = (v[3 * s + 1] as number) - zeroG;
      const az = (v[3 * s + 2] as number) - zeroG;
      misfit[i * SENSORS + s] = Math.abs(Math.sqrt(ax * ax + ay * ay + az * az) - 1.0);
    }
  }
  return medianInPlace(misfit);
}

/** Learn the recording from `n` samples of its two channels (full scale). */
export function analyse(left: Float32Array, right: Float32Array, n: number, fs: number): Analysis {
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

  // Which edge starts the cycle, and the data channel's polarity: of the four readings (sync as
  // it came or inverted, data as it came or inverted) the right one makes every sensor read
  // |a| = 1 g on the board's own scale.
  const guess = fs / NOMINAL_CYCLE_HZ;
  const levelCycles = findCycles(
    sync,
    swing,
    Math.max(2, Math.trunc(((0.25 * guess) / 2) * 0.8)),
    n,
  );
  const { levels, centers } = cycleLevels(data, n, levelCycles, coupling, fs);
  const ref = REFERENCE_SLOT;
  const other = (ref + SLOTS_PER_CYCLE / 2) % SLOTS_PER_CYCLE;
  const candidates: { syncSign: number; dataSign: number; misfit: number }[] = [];
  for (const sSync of [1.0, -1.0]) {
    for (const sData of [1.0, -1.0]) {
      candidates.push({
        syncSign: sSync,
        dataSign: sData,
        misfit: sphereMisfit(
          levels,
          centers,
          levelCycles.count,
          sSync > 0 ? ref : other,
          sData,
          coupling.syncAmplitudeFs,
        ),
      });
    }
  }
  const ranked = candidates.slice().sort((a, b) => a.misfit - b.misfit);
  const best = ranked[0] as (typeof ranked)[number];
  const second = ranked[1] as (typeof ranked)[number];
  if (second.misfit < REFERENCE_CONTRAST * best.misfit) {
    notes.push(
      "the channels' polarity was hard to tell (readings far from 1 g either way: is the " +
        'line-in gain the same on both channels?)',
    );
  }
  if (best.syncSign < 0) notes.push('the sync arrived inverted; cycles start on its rising edges');
  if (best.dataSign < 0)
    notes.push('the multiplexer channel arrived inverted; decoded as inverted');
  notes.push(`|a| misfit on the board's scale: ${best.misfit.toFixed(3)} g`);

  // The anti-aliasing filter's ringing, from the restored sync (needed at low rates only).
  let step: StepResponse | null = null;
  if (period / SLOTS_PER_CYCLE < MAX_SAMPLES_PER_SLOT) {
    const inverse = new InverseCoupling(coupling, fs);
    const restored = new Float64Array(n);
    for (let i = 0; i < n; i++) restored[i] = inverse.step(sync[i] as number);
    cycles = findCycles(sync, swing, Math.max(2, Math.trunc(period / 10)), n);
    const halfWidth = Math.trunc(Math.min(48, (0.35 * period) / 2));
    step = measureStepResponse(restored, n, cycles, halfWidth);
    if (step !== null && worstLeak(step, cycles) < MIN_LEAK) step = null;
  }
  return {
    sampleRateHz: fs,
    syncChannel: syncCh,
    dataChannel: dataCh,
    syncSign: best.syncSign,
    dataSign: best.dataSign,
    coupling,
    cycleHz,
    periodSamples: fs / cycleHz,
    syncSwingFs: swing,
    step,
    swapped: syncCh !== SYNC_CHANNEL,
    notes,
  };
}
