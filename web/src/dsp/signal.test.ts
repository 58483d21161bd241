import { describe, expect, it } from 'vitest';
import {
  AXES,
  DATA_SLOTS,
  FLAGS,
  FRAME_COLUMNS,
  FRAME_FIRST_SLOT_COLUMN,
  FRAME_FLAGS_COLUMN,
  FRAME_T_COLUMN,
  REFERENCE_SLOT,
  SENSORS,
  SLOTS_PER_CYCLE,
  SLOT_AXIS,
  SLOT_SENSOR,
  SYNC_HIGH_FROM_SLOT,
  SYNC_LOW_SLOTS,
} from './signal';

describe('signal contract', () => {
  it('maps every data slot to a distinct (sensor, axis), and covers every pair once', () => {
    const pairs = new Set(SLOT_SENSOR.map((s, slot) => `${s}:${SLOT_AXIS[slot]}`));
    expect(pairs.size).toBe(DATA_SLOTS);
    expect(DATA_SLOTS).toBe(SENSORS * AXES.length);
  });

  it('keeps the reference slot out of the data slots, inside the cycle', () => {
    expect(REFERENCE_SLOT).toBeGreaterThanOrEqual(DATA_SLOTS);
    expect(REFERENCE_SLOT).toBeLessThan(SLOTS_PER_CYCLE);
  });

  it('splits the cycle in two halves of sync', () => {
    expect(SYNC_LOW_SLOTS[0]).toBe(0);
    expect(SYNC_HIGH_FROM_SLOT * 2).toBe(SLOTS_PER_CYCLE);
  });

  it('names frame columns t, s<sensor><axis> per data slot, then flags', () => {
    expect(FRAME_COLUMNS[FRAME_T_COLUMN]).toBe('t');
    expect(FRAME_FLAGS_COLUMN).toBe(FRAME_COLUMNS.length - 1);
    SLOT_SENSOR.forEach((sensor, slot) => {
      const axis = AXES[SLOT_AXIS[slot] ?? -1];
      expect(FRAME_COLUMNS[FRAME_FIRST_SLOT_COLUMN + slot]).toBe(`s${sensor + 1}${axis}`);
    });
  });

  it('has one distinct bit per flag', () => {
    const bits = Object.values(FLAGS);
    expect(bits.reduce((a, b) => a | b, 0)).toBe(bits.reduce((a, b) => a + b, 0));
  });
});
