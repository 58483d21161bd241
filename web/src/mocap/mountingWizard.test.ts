import { describe, expect, it } from 'vitest';
import { limbFromSensor } from './mounting';
import { MountingWizard, posePrompts } from './mountingWizard';

/** Frames of two sensors (positions 1 and 3) mounted by R1, R2, reading gravity g_limb. */
function frames(
  R: Float64Array[],
  gLimb: [number, number, number],
  n: number,
  jitter: number,
  seed: number,
): Float64Array[] {
  const out: Float64Array[] = [];
  for (let i = 0; i < n; i++) {
    const v = new Float64Array(15);
    R.forEach((Rk, k) => {
      const s = 2 * k + 1;
      for (let a = 0; a < 3; a++) {
        // a_sensor = Rᵀ · g_limb
        const x =
          (Rk[a] as number) * gLimb[0] +
          (Rk[3 + a] as number) * gLimb[1] +
          (Rk[6 + a] as number) * gLimb[2];
        v[3 * s + a] = x + jitter * Math.sin(1.3 * i + 2.1 * a + seed + k);
      }
    });
    out.push(v);
  }
  return out;
}

describe('MountingWizard', () => {
  const R1 = limbFromSensor([0.3, 0.1, -0.95], [0.9, -0.4, 0.2]);
  const R2 = limbFromSensor([-0.5, 0.5, -0.7], [0.2, 0.9, 0.4]);
  const bones = [{ name: 'upper_arm' }, { name: 'forearm' }];

  it('takes pose V, then pose H, and calibrates the whole chain', () => {
    const w = new MountingWizard(bones, [1, 3], 60);
    const changes: string[] = [];
    const run = (fs: Float64Array[]) =>
      fs.forEach((f) => w.push(f) && changes.push(`${w.stage}: ${w.message}`));
    run(frames([R1, R2], [1, 0, 0], 70, 0.001, 1)); // hanging, still
    expect(w.stage).toBe('h');
    run(frames([R1, R2], [1, 0, 0], 90, 0.001, 2)); // still hanging: not pose H
    expect(w.stage).toBe('h');
    run(frames([R1, R2], [0, 0, -1], 70, 0.001, 3)); // raised to horizontal
    expect(changes).toEqual(['h: Pose 1 taken.', 'done: Calibrated and saved.']);
    const got = w.results.forearm!.R_limb_from_sensor.flat();
    got.forEach((x, i) => expect(x).toBeCloseTo(R2[i] as number, 2));
    expect(w.push(new Float64Array(15))).toBe(false); // done: frames are ignored
  });

  it('asks again from pose V when a pose was not good, saying why', () => {
    const w = new MountingWizard(bones, [1, 3], 60);
    frames([R1, R2], [1, 0, 0], 70, 0.001, 1).forEach((f) => w.push(f));
    // pose H held at 60 degrees from V: off by 30 degrees
    const c = Math.cos(Math.PI / 3);
    const s = Math.sin(Math.PI / 3);
    frames([R1, R2], [c, 0, -s], 70, 0.001, 4).forEach((f) => w.push(f));
    expect(w.stage).toBe('v');
    expect(w.message).toMatch(/^Once more, please: upper arm: the two poses are 60 degrees apart/);
    expect(w.results.upper_arm?.problems.length).toBeGreaterThan(0);
  });

  it('asks the actor in words that fit the limb', () => {
    expect(posePrompts('torso').v).toBe('Stand upright and still');
    expect(posePrompts('right_thigh').h).toBe('Lie on your back, leg straight');
    expect(posePrompts('left_upper_arm').v).toBe('Let the arm hang straight down');
  });
});
