/**
 * A small model of the board and a sound card, for the tests and the benchmark (the real
 * simulator is server/accmocap/sim; this one only has to be honest about what the decoder must
 * undo). The board (DESIGN.md section 1): a 16-slot staircase on the left, the counter's MSB on
 * the right, from a board profile's voltages (default: shared/boards/accmocap-v1.json), with an
 * optional gain imbalance between the channels. The card: each sample is the mean of the
 * signal over its own interval (a gentle anti-aliasing), a second-order high-pass, a little
 * noise, and optional silence (a pulled cable).
 */
import { DEFAULT_BOARD, zeroGVolts, type BoardProfile } from './boardProfile';
import { REFERENCE_SLOT, SLOT_AXIS, SLOT_SENSOR, SLOTS_PER_CYCLE, SYNC_LOW_SLOTS } from './signal';

export interface BoardOptions {
  sampleRateHz: number; // Hz
  durationS: number; // s
  cycleHz?: number; // Hz, the 555's rate (default 59.3)
  /** Gravity in each sensor's frame (g), one [x, y, z] per sensor; default: five poses. */
  gravity?: readonly (readonly [number, number, number])[];
  cornerHz?: number; // Hz, the high-pass corner (0: DC coupled; default 8)
  q?: number; // the high-pass Q (default 0.7071)
  noiseFs?: number; // rms noise, full scale (default 3e-5)
  silence?: { fromS: number; toS: number }; // both channels zero (a pulled cable)
  board?: BoardProfile; // the board's voltages (default: the project's own board)
  imbalanceDb?: number; // dB, the left channel's gain over the right's (default 0)
  seed?: number;
}

export interface BoardSignal {
  left: Float32Array; // the multiplexer staircase, full scale
  right: Float32Array; // the sync, full scale
  /** What a perfect decoder gives per frame: slot level minus the reference (15, full scale). */
  expected: Float64Array;
  cycleHz: number; // Hz
  /** Samples from the start to the k-th falling edge: k / cycleHz * fs + phase. */
  fallSample(k: number): number;
}

const DEFAULT_GRAVITY: readonly (readonly [number, number, number])[] = [
  [0, 0, -1],
  [0.6, 0, -0.8],
  [0, -1, 0],
  [0.48, 0.6, 0.64],
  [-1, 0, 0],
];

const SUB = 16; // sub-samples per sample of the anti-aliasing mean
const PHASE_CYCLES = 0.37; // where in its cycle the board is at the first sample

export function boardSignal(o: BoardOptions): BoardSignal {
  const fs = o.sampleRateHz;
  const cycleHz = o.cycleHz ?? 59.3;
  const gravity = o.gravity ?? DEFAULT_GRAVITY;
  const n = Math.round(o.durationS * fs);
  const board = o.board ?? DEFAULT_BOARD;
  const fsPerVolt = 0.5 / (board.supply_volts / 2); // the sync swings 0 V .. supply as -0.5 .. 0.5 FS
  const leftGain = Math.pow(10, (o.imbalanceDb ?? 0) / 20);
  // slot voltages: a sensor axis reads zero_g + volts_per_g * (its gravity component)
  const slotVolts = new Float64Array(SLOTS_PER_CYCLE);
  for (let k = 0; k < SLOTS_PER_CYCLE; k++) {
    if (k === REFERENCE_SLOT) slotVolts[k] = board.reference_volts;
    else {
      const g = gravity[SLOT_SENSOR[k] as number] as readonly number[];
      slotVolts[k] =
        zeroGVolts(board) + board.sensor_volts_per_g * (g[SLOT_AXIS[k] as number] as number);
    }
  }
  let mean = 0;
  for (let k = 0; k < SLOTS_PER_CYCLE; k++) mean += (slotVolts[k] as number) / SLOTS_PER_CYCLE;
  const expected = new Float64Array(SLOTS_PER_CYCLE - 1);
  for (let k = 0, j = 0; k < SLOTS_PER_CYCLE; k++) {
    if (k !== REFERENCE_SLOT) {
      expected[j++] =
        ((slotVolts[k] as number) - (slotVolts[REFERENCE_SLOT] as number)) * fsPerVolt * leftGain;
    }
  }
  const left = new Float32Array(n);
  const right = new Float32Array(n);
  const hpL = new HighPass(o.cornerHz ?? 8, o.q ?? 0.7071, fs);
  const hpR = new HighPass(o.cornerHz ?? 8, o.q ?? 0.7071, fs);
  let seed = (o.seed ?? 1) >>> 0;
  const noise = (): number => {
    // two uniform draws: a triangular deviate, rms 1/sqrt(6) of its half-width
    seed = (Math.imul(seed, 1664525) + 1013904223) >>> 0;
    const u1 = seed / 4294967296;
    seed = (Math.imul(seed, 1664525) + 1013904223) >>> 0;
    const u2 = seed / 4294967296;
    return (u1 + u2 - 1) * Math.sqrt(6);
  };
  const noiseFs = o.noiseFs ?? 3e-5;
  for (let i = 0; i < n; i++) {
    let dl = 0;
    let sr = 0;
    for (let s = 0; s < SUB; s++) {
      const t = (i - 0.5 + (s + 0.5) / SUB) / fs;
      const phase = t * cycleHz + PHASE_CYCLES;
      const slot = Math.floor((phase - Math.floor(phase)) * SLOTS_PER_CYCLE);
      dl += ((slotVolts[slot] as number) - mean) * fsPerVolt * leftGain;
      sr += slot <= SYNC_LOW_SLOTS[1] ? -0.5 : 0.5;
    }
    let l = hpL.step(dl / SUB) + noiseFs * noise();
    let r = hpR.step(sr / SUB) + noiseFs * noise();
    const tS = i / fs;
    if (o.silence && tS >= o.silence.fromS && tS < o.silence.toS) {
      l = 0;
      r = 0;
    }
    left[i] = l;
    right[i] = r;
  }
  return {
    left,
    right,
    expected,
    cycleHz,
    fallSample: (k) => ((k - PHASE_CYCLES) / cycleHz) * fs,
  };
}

/** A bilinear second-order high-pass, s^2 / (s^2 + (w/q) s + w^2); corner 0 passes DC. */
class HighPass {
  private readonly b: [number, number, number];
  private readonly a: [number, number];
  private z0 = 0;
  private z1 = 0;
  private readonly pass: boolean;

  constructor(cornerHz: number, q: number, fs: number) {
    this.pass = cornerHz <= 0;
    const w = 2 * Math.PI * cornerHz;
    const k = 2 * fs;
    const d0 = k * k + (w * k) / q + w * w;
    this.b = [(k * k) / d0, (-2 * k * k) / d0, (k * k) / d0];
    this.a = [(2 * w * w - 2 * k * k) / d0, (k * k - (w * k) / q + w * w) / d0];
  }

  step(x: number): number {
    if (this.pass) return x;
    const y = this.b[0] * x + this.z0;
    this.z0 = this.b[1] * x - this.a[0] * y + this.z1;
    this.z1 = this.b[2] * x - this.a[1] * y;
    return y;
  }
}
