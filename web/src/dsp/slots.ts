/**
 * Slot levels: the settled part of each slot averaged (Python twin: slot_windows and slot_levels
 * in server/accmocap/decode/slots.py).
 *
 * DESIGN.md section 1: the anti-aliasing filter rings at every slot transition, so only the
 * middle of a slot is averaged. Sample n stands for the interval [n - 1/2, n + 1/2); a window
 * takes the whole samples inside it and the covered fraction of the two at its ends, so the
 * average does not jump by a sample as the 555's timing slides past the sample grid.
 */
import { SLOTS_PER_CYCLE } from './signal';
import { tuning } from './tuning';

/** The part of a slot that is averaged (fractions of its length): the anti-aliasing filter is
 * linear phase, so its ringing is symmetric about each transition. */
export const SETTLE_FROM = tuning('slots', 'settle_from');
export const SETTLE_TO = tuning('slots', 'settle_to');

/** Windows [a, b) (samples) of the settled part of each of a cycle's 16 slots. */
export function slotWindows(bounds: Float64Array, a: Float64Array, b: Float64Array): void {
  for (let k = 0; k < SLOTS_PER_CYCLE; k++) {
    const start = bounds[k] as number;
    const length = (bounds[k + 1] as number) - start;
    a[k] = start + SETTLE_FROM * length;
    b[k] = start + SETTLE_TO * length;
  }
}

/**
 * Mean of x over each window and the window's centre. `x` is a ring buffer: sample n is at
 * x[n & mask] (a whole array with mask -1 works too); every sample a window touches must be
 * there.
 */
export function slotLevels(
  x: Float64Array,
  mask: number,
  a: Float64Array,
  b: Float64Array,
  levels: Float64Array,
  centers: Float64Array,
): void {
  for (let k = 0; k < SLOTS_PER_CYCLE; k++) {
    const ak = a[k] as number;
    const bk = b[k] as number;
    const first = Math.ceil(ak + 0.5); // first sample wholly inside
    const last = Math.max(Math.floor(bk - 0.5), first - 1); // last sample wholly inside
    let inner = 0;
    for (let i = first; i <= last; i++) inner += x[i & mask] as number;
    const wLeft = Math.min(Math.max(first - 0.5 - ak, 0.0), 1.0);
    const wRight = Math.min(Math.max(bk - (last + 0.5), 0.0), 1.0);
    const total =
      inner + wLeft * (x[(first - 1) & mask] as number) + wRight * (x[(last + 1) & mask] as number);
    levels[k] = total / (bk - ak);
    centers[k] = 0.5 * (ak + bk);
  }
}
