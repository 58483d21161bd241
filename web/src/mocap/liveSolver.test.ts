import { describe, expect, it } from 'vitest';
import { limbFromSensor } from './mounting';
import { LiveSolver } from './liveSolver';
import { lowpassCausal } from './smoothing';
import { boneQuaternion, solveFrames } from './solve';

describe('LiveSolver', () => {
  it('solves each frame as the batch solver does, after the same causal smoothing', () => {
    // two bones on sensors 2 and 0, a slow swing with noise, 60 frames a second
    const R = limbFromSensor([0.2, -0.1, -0.97], [0.95, 0.3, 0.1]);
    const bones = [
      { sensor: 2, R_limb_from_sensor: R },
      { sensor: 0, R_limb_from_sensor: [1, 0, 0, 0, 1, 0, 0, 0, 1] },
      { sensor: -1, R_limb_from_sensor: [1, 0, 0, 0, 1, 0, 0, 0, 1] },
    ];
    const n = 120;
    const columns = Array.from({ length: 15 }, (_, c) =>
      Float64Array.from(
        { length: n },
        (_, i) => Math.sin(i / 17 + c) * 0.6 + 0.01 * Math.cos(7 * i),
      ),
    );
    const live = new LiveSolver(bones, 60, 6);
    for (let i = 0; i < n; i++) live.push(columns.map((col) => col[i] as number));
    // the batch solver on the causally smoothed columns, unsmoothed itself
    const smoothed = columns.map((col) => lowpassCausal(Float64Array.from(col), 6, 60));
    const batch = solveFrames(smoothed, n, bones);
    for (let k = 0; k < 8; k++) {
      expect(live.quat[k]).toBeCloseTo(batch.quat[4 * 3 * (n - 1) + k] as number, 5);
    }
    // a bone without a sensor stays at rest
    expect(Array.from(live.quat.subarray(8, 12))).toEqual([0, 0, 0, 1]);
  });

  it('a still sensor hanging down gives the bone pointing down', () => {
    const q = new Float32Array(4);
    boneQuaternion([1, 0, 0, 0, 1, 0, 0, 0, 1], 1, 0, 0, q, 0); // gravity along the bone
    const [x, y, z, w] = q as unknown as [number, number, number, number];
    expect(2 * (x * z - y * w)).toBeCloseTo(-1, 6); // the bone's direction, z component
  });
});
