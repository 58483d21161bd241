/**
 * Board profiles: the voltages of one build of the board (shared/boards, DESIGN.md section 1).
 * Python twin: server/accmocap/board_profile.py. Optional everywhere: without one the decoder
 * finds the start edge from the signal alone and takes the data polarity from the sync's; with
 * one it can decide that polarity from the board and decode a take too still to tell otherwise.
 */
import accmocapV1 from '@shared/boards/accmocap-v1.json';

export interface BoardProfile {
  name: string;
  description?: string;
  supply_volts: number; // V; the sync swings from 0 V to this
  zero_g_volts?: number; // V, a sensor axis at 0 g (default: half the supply)
  reference_volts: number; // V, slot 15
  sensor_volts_per_g: number; // V/g
}

/** A reference this close to zero g (in g) cannot tell the data channel's polarity. */
export const POLARITY_MIN_OFFSET_G = 0.25;

/** The project's own board (shared/boards/accmocap-v1.json), the simulator's default. */
export const DEFAULT_BOARD: Readonly<BoardProfile> = Object.freeze({
  name: accmocapV1.name,
  description: accmocapV1.description,
  supply_volts: accmocapV1.supply_volts,
  zero_g_volts: accmocapV1.zero_g_volts,
  reference_volts: accmocapV1.reference_volts,
  sensor_volts_per_g: accmocapV1.sensor_volts_per_g,
});

/** V, a sensor axis at 0 g. */
export function zeroGVolts(b: BoardProfile): number {
  return b.zero_g_volts ?? b.supply_volts / 2;
}

/** g, how far the sensors' zero g sits above the reference (negative: below). */
export function referenceOffsetG(b: BoardProfile): number {
  return (zeroGVolts(b) - b.reference_volts) / b.sensor_volts_per_g;
}

/** Whether the reference sits far enough from zero g to tell the data polarity. */
export function tellsPolarity(b: BoardProfile): boolean {
  return Math.abs(referenceOffsetG(b)) >= POLARITY_MIN_OFFSET_G;
}
