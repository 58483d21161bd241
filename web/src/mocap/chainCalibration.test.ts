import { describe, expect, it } from 'vitest';
import { calibrateChain } from './chainCalibration';
import { limbFromSensor } from './mounting';

/** Interleaved frames of S sensors holding directions dirs[k], with per-frame noise. */
function pose(dirs: number[][], frames: number, noise: number, seed: number): Float64Array {
  let s = seed;
  const rnd = () => ((s = (s * 16807) % 2147483647) / 2147483647 - 0.5) * 2;
  const out = new Float64Array(frames * dirs.length * 3);
  for (let i = 0; i < frames; i++)
    dirs.forEach((d, k) => {
      for (let a = 0; a < 3; a++)
        out[3 * (i * dirs.length + k) + a] = (d[a] as number) + noise * rnd();
    });
  return out;
}

/** The reading of gravity g_limb by a sensor mounted with R (R_limb_from_sensor): Rᵀ g. */
const reading = (R: Float64Array, g: number[]) =>
  [0, 1, 2].map((j) => g.reduce((acc, gi, i) => acc + (R[3 * i + j] as number) * gi, 0));

describe('calibrateChain', () => {
  const R1 = limbFromSensor([0.2, -0.3, -0.93], [0.9, 0.4, 0.1]);
  const R2 = limbFromSensor([-0.5, 0.1, -0.86], [0.1, 0.99, 0.05]);
  const bones = [{ name: 'upper_arm' }, { name: 'forearm' }];

  it('calibrates every sensor of a chain at once from the two poses', () => {
    const h = pose([reading(R1, [0, 0, -1]), reading(R2, [0, 0, -1])], 60, 0.002, 1);
    const v = pose([reading(R1, [1, 0, 0]), reading(R2, [1, 0, 0])], 60, 0.002, 2);
    const out = calibrateChain(bones, h, v);
    expect(out.problems).toEqual([]);
    out.calibrations
      .forearm!.R_limb_from_sensor.flat()
      .forEach((x, i) => expect(x).toBeCloseTo(R2[i] as number, 2));
    out.calibrations
      .upper_arm!.R_limb_from_sensor.flat()
      .forEach((x, i) => expect(x).toBeCloseTo(R1[i] as number, 2));
  });

  it('names the bone and the pose to hold again when a pose was not still', () => {
    const h = pose([reading(R1, [0, 0, -1]), reading(R2, [0, 0, -1])], 60, 0.002, 3);
    const v = pose([reading(R1, [1, 0, 0]), reading(R2, [1, 0, 0])], 60, 0.2, 4);
    const out = calibrateChain(bones, h, v);
    expect(out.problems.some((p) => p.startsWith('forearm: the second pose was not still'))).toBe(
      true,
    );
  });
});
