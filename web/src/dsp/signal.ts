/**
 * The board's signal contract (DESIGN.md section 1), read from shared/signal.json.
 *
 * Every module takes its constants from here; none repeats the numbers. A build's voltages are
 * not part of the contract: they are an optional board profile (boardProfile.ts, shared/boards). The Python twin is
 * server/accmocap/signal.py. The JSON is checked once, at import, so a broken contract fails
 * loudly instead of shifting slots.
 */
import contract from '@shared/signal.json';

function fail(what: string): never {
  throw new Error(`shared/signal.json is inconsistent: ${what}`);
}

/** Samples of one multiplexer cycle are split into this many slots. */
export const SLOTS_PER_CYCLE: number = contract.slots_per_cycle;
/** The slot that carries the stabilised reference voltage. */
export const REFERENCE_SLOT: number = contract.reference_slot;
/** Number of tri-axis sensors on the board. */
export const SENSORS: number = contract.sensors;
/** Axis names, in axis-index order ("x", "y", "z"). */
export const AXES: readonly string[] = Object.freeze([...contract.axes]);

const slotMap = [...contract.slot_map].sort((a, b) => a.slot - b.slot);
slotMap.forEach((entry, i) => {
  if (entry.slot !== i) fail(`slot_map has no entry for slot ${i}`);
  if (entry.sensor < 0 || entry.sensor >= SENSORS) fail(`slot ${i} names sensor ${entry.sensor}`);
  if (entry.axis < 0 || entry.axis >= AXES.length) fail(`slot ${i} names axis ${entry.axis}`);
});
if (slotMap.length + 1 !== SLOTS_PER_CYCLE || REFERENCE_SLOT !== slotMap.length) {
  fail('the data slots and the reference slot do not fill one cycle');
}

/** Number of slots that carry accelerometer data (all but the reference). */
export const DATA_SLOTS: number = slotMap.length;
/** SLOT_SENSOR[slot] is the sensor (0-based) a data slot belongs to. */
export const SLOT_SENSOR: readonly number[] = Object.freeze(slotMap.map((e) => e.sensor));
/** SLOT_AXIS[slot] is the axis (0 x, 1 y, 2 z) a data slot carries. */
export const SLOT_AXIS: readonly number[] = Object.freeze(slotMap.map((e) => e.axis));

/** Channel index (in the WAV / the capture stream) of the multiplexer staircase. */
export const DATA_CHANNEL: number = contract.data_channel;
/** Channel index of the counter's most significant bit (the sync square wave). */
export const SYNC_CHANNEL: number = contract.sync_channel;
/** First and last slot (inclusive) during which the sync channel is low. */
export const SYNC_LOW_SLOTS: readonly [number, number] = Object.freeze([
  contract.sync.low_slots[0] ?? fail('sync.low_slots is empty'),
  contract.sync.low_slots[1] ?? fail('sync.low_slots needs two entries'),
] as const);
/** The slot whose start is the sync channel's rising edge. */
export const SYNC_HIGH_FROM_SLOT: number = SYNC_LOW_SLOTS[1] + 1;
/** Which sync edge starts a cycle (slot 0). */
export const CYCLE_START_EDGE: string = contract.sync.cycle_start_edge;

/** Nominal cycle rate, Hz. The 555 is not a crystal: measure it, never assume it. */
export const NOMINAL_CYCLE_HZ: number = contract.nominal_cycle_hz;
/** Expected offset of the real cycle rate from nominal, as a fraction of nominal. */
export const CYCLE_HZ_TOLERANCE: number = contract.cycle_hz_tolerance;
/** Lowest and highest sample rate a recording may have, Hz. */
export const SAMPLE_RATE_RANGE_HZ: readonly [number, number] = Object.freeze([
  contract.sample_rates_hz[0] ?? fail('sample_rates_hz is empty'),
  contract.sample_rates_hz[1] ?? fail('sample_rates_hz needs two entries'),
] as const);

/** Column names of a frame: "t", then one per data slot, then "flags". */
export const FRAME_COLUMNS: readonly string[] = Object.freeze([...contract.frame_columns]);
if (FRAME_COLUMNS.length !== DATA_SLOTS + 2) fail('frame_columns is not t + data slots + flags');

function columnIndex(name: string): number {
  const i = FRAME_COLUMNS.indexOf(name);
  return i >= 0 ? i : fail(`frame_columns has no "${name}"`);
}
/** Index of the time column (seconds) in a frame. */
export const FRAME_T_COLUMN: number = columnIndex('t');
/** Index of the quality-flags column in a frame. */
export const FRAME_FLAGS_COLUMN: number = columnIndex('flags');
/** Index in a frame of the first data slot's value; slot k is at FRAME_FIRST_SLOT_COLUMN + k. */
export const FRAME_FIRST_SLOT_COLUMN: number = FRAME_T_COLUMN + 1;

/** Per-frame quality bits, OR-ed into the flags column. */
export const FLAGS = Object.freeze({
  /** Samples were missing (gap, dropout) before this frame. */
  gapBefore: contract.flags.gap_before,
  /** Some sample in this frame hit full scale. */
  clipped: contract.flags.clipped,
  /** The signal was too weak to trust the levels. */
  weakSignal: contract.flags.weak_signal,
  /** The decoder had not (re)locked onto the cycle. */
  notLocked: contract.flags.not_locked,
} as const satisfies Record<string, number>);

const flagBits = Object.values(FLAGS);
if (flagBits.some((bit) => bit <= 0 || (bit & (bit - 1)) !== 0)) fail('a flag is not one bit');
if (new Set(flagBits).size !== flagBits.length) fail('two flags share a bit');
