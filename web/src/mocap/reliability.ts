/**
 * Per-frame reliability from | |a| − 1 | (DESIGN.md section 2, item 5): 1 at |a| = 1 g, falling
 * linearly to 0 at UNRELIABLE_ERROR_G off it; a frame below RELIABLE_THRESHOLD shows on the
 * timeline.
 *
 * Python twin: server/accmocap/mocap/reliability.py (shared/vectors/mocap.reliability).
 */

export const UNRELIABLE_ERROR_G = 0.3; // g
export const RELIABLE_THRESHOLD = 0.5;

export function accelErrorG(x: number, y: number, z: number): number {
  return Math.abs(Math.sqrt(x * x + y * y + z * z) - 1); // g-sized values: no underflow
}

export function reliability(x: number, y: number, z: number): number {
  const r = 1 - accelErrorG(x, y, z) / UNRELIABLE_ERROR_G;
  return r < 0 ? 0 : r > 1 ? 1 : r;
}
