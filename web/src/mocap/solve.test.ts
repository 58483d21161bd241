import { describe, expect, it } from 'vitest';
import { limbFromSensor } from './mounting';
import { globalFromLimb, globalFromLimbQuaternion } from './orientation';
import { LowpassLive, lowpassCausal } from './smoothing';
import { settleFrames, solveFrames, solveRangeInto, solveRootM } from './solve';
import { TwistTrack, setKey, wrapRad } from './twist';

/** Rotation matrix (row-major) of a unit quaternion (x, y, z, w). */
function quatToMat(q: ArrayLike<number>, o = 0): number[] {
  const x = q[o] as number;
  const y = q[o + 1] as number;
  const z = q[o + 2] as number;
  const w = q[o + 3] as number;
  return [
    1 - 2 * (y * y + z * z),
    2 * (x * y - z * w),
    2 * (x * z + y * w),
    2 * (x * y + z * w),
    1 - 2 * (x * x + z * z),
    2 * (y * z - x * w),
    2 * (x * z - y * w),
    2 * (y * z + x * w),
    1 - 2 * (x * x + y * y),
  ];
}

function rng(seed: number) {
  let s = seed >>> 0;
  return () => {
    s = (s * 1664525 + 1013904223) >>> 0;
    return s / 2 ** 32 - 0.5;
  };
}

describe('orientation', () => {
  it('the quaternion form is the matrix form, twist included', () => {
    const r = rng(1);
    const R = new Float64Array(9);
    const q = new Float64Array(4);
    for (let k = 0; k < 200; k++) {
      const [x, y, z, t] = [r(), r(), r(), 6 * r()];
      globalFromLimb(x, y, z, t, R);
      globalFromLimbQuaternion(x, y, z, t, q);
      quatToMat(q).forEach((v, i) => expect(v).toBeCloseTo(R[i] as number, 12));
    }
  });

  it('no flip and no NaN at and near the antipode', () => {
    const R = new Float64Array(9);
    for (const eps of [1e-6, 1e-12, 1e-300, 0]) {
      globalFromLimb(eps, 0, 1, 0, R);
      expect(Array.from(R).every(Number.isFinite)).toBe(true);
      expect(R[8]).toBeCloseTo(-1, 10); // limb z now points down: the reading went to ĝ
    }
  });
});

describe('solveFrames', () => {
  it('agrees with the per-frame functions and marks the unreliable frames', () => {
    const n = 500;
    const r = rng(2);
    const cols = Array.from({ length: 15 }, () => new Float64Array(n));
    for (let i = 0; i < n; i++) for (let c = 0; c < 15; c++) (cols[c] as Float64Array)[i] = r();
    const M = limbFromSensor([0.1, 0.2, -0.9], [0.95, 0.05, 0.1]);
    const solved = solveFrames(cols, n, [
      { sensor: 2, R_limb_from_sensor: M },
      { sensor: 4, R_limb_from_sensor: [1, 0, 0, 0, 1, 0, 0, 0, 1] },
    ]);
    const R = new Float64Array(9);
    const aLimb = new Float64Array(3);
    for (const i of [0, 17, 499]) {
      const s = [6, 7, 8].map((c) => (cols[c] as Float64Array)[i] as number);
      aLimb[0] = (M[0] as number) * s[0]! + (M[1] as number) * s[1]! + (M[2] as number) * s[2]!;
      aLimb[1] = (M[3] as number) * s[0]! + (M[4] as number) * s[1]! + (M[5] as number) * s[2]!;
      aLimb[2] = (M[6] as number) * s[0]! + (M[7] as number) * s[1]! + (M[8] as number) * s[2]!;
      globalFromLimb(aLimb[0], aLimb[1], aLimb[2], 0, R);
      quatToMat(solved.quat, 4 * (i * 2)).forEach((v, k) =>
        expect(v).toBeCloseTo(R[k] as number, 5),
      );
    }
    // random values are nowhere near 1 g: every frame is unreliable
    expect(Math.max(...solved.reliability)).toBeLessThan(0.5);
  });

  it('a take solved range by range as it loads is the take solved whole', () => {
    // a slow swing of sensor 0 with noise, smoothed at 6 Hz: what a progressive load solves
    const n = 3000;
    const r = rng(5);
    const cols = Array.from({ length: 15 }, () => new Float32Array(n));
    for (let i = 0; i < n; i++) {
      const a = 0.8 * Math.sin(i / 90);
      (cols[0] as Float32Array)[i] = Math.sin(a) + 0.05 * r();
      (cols[1] as Float32Array)[i] = 0.05 * r();
      (cols[2] as Float32Array)[i] = -Math.cos(a) + 0.05 * r();
    }
    const bones = [
      { sensor: 0, R_limb_from_sensor: [1, 0, 0, 0, 1, 0, 0, 0, 1] },
      { sensor: -1, R_limb_from_sensor: [1, 0, 0, 0, 1, 0, 0, 0, 1] },
    ];
    const options = { cutoffHz: 6, frameHz: 60 };
    const whole = solveFrames(cols, n, bones, options);
    const out = { n, bones: 2, quat: new Float32Array(8 * n), reliability: new Float32Array(n) };
    const m = settleFrames(options);
    let known = 0;
    for (const size of [200, 37, 900, 1863]) {
      const from = Math.max(0, known - m); // the previous range's tail, solved again
      known += size;
      solveRangeInto(cols, known, bones, options, out, from, known);
    }
    let worst = 0;
    for (let k = 0; k < 8 * n; k++)
      worst = Math.max(worst, Math.abs((out.quat[k] as number) - (whole.quat[k] as number)));
    expect(worst).toBeLessThan(1e-6);
    expect(Array.from(out.reliability)).toEqual(Array.from(whole.reliability));
    // without the tail solved again the seam shows: the warm-up is what makes them equal
    const naive = { ...out, quat: new Float32Array(8 * n) };
    solveRangeInto(cols, 200, bones, options, naive, 0, 200);
    let seam = 0;
    for (let k = 0; k < 8 * 200; k++)
      seam = Math.max(seam, Math.abs((naive.quat[k] as number) - (whole.quat[k] as number)));
    expect(seam).toBeGreaterThan(1e-4);
  });
});

describe('smoothing', () => {
  it('the live filter is the causal batch filter', () => {
    const x = Float64Array.from({ length: 100 }, (_, i) => Math.sin(i / 5) + (i === 40 ? 2 : 0));
    const live = new LowpassLive(6, 60);
    const y = lowpassCausal(Float64Array.from(x), 6, 60);
    x.forEach((v, i) => expect(live.push(v)).toBeCloseTo(y[i] as number, 14));
  });
});

describe('twist keys', () => {
  it('cross ±180 degrees the short way and keys replace keys at the same time', () => {
    let keys = setKey([], { t_s: 0, twist_rad: (179 * Math.PI) / 180 });
    keys = setKey(keys, { t_s: 1, twist_rad: (-179 * Math.PI) / 180 });
    keys = setKey(keys, { t_s: 1.001, twist_rad: (-178 * Math.PI) / 180 });
    expect(keys).toHaveLength(2);
    const track = new TwistTrack(keys);
    let prev = track.at(0);
    for (let t = 0.01; t <= 1.001; t += 0.01) {
      const v = track.at(t);
      expect(Math.abs(wrapRad(v - prev))).toBeLessThan(0.01);
      prev = v;
    }
  });
});

describe('solveRootM (ground contact, issue 12 item 6)', () => {
  // the legs template: pelvis up, thighs and shins; every sensor mounted as the limb
  const I = [1, 0, 0, 0, 1, 0, 0, 0, 1];
  const shape = {
    parents: [-1, 0, 1, 0, 3],
    lengthM: [0.1, 0.45, 0.43, 0.45, 0.43],
    offsetM: [0, 0, 0, -0.1, -0.1, 0, 0, 0, 0, -0.1, 0.1, 0, 0, 0, 0],
    rootM: [0, 0, 1],
  };
  const bones = [0, 1, 2, 3, 4].map((sensor) => ({ sensor, R_limb_from_sensor: I }));
  // frame 0: standing (pelvis up: gravity −x; legs hang: +x); frame 1: kneeling, both shins flat
  const frames = [
    [-1, 0, 0, 1, 0, 0, 1, 0, 0, 1, 0, 0, 1, 0, 0],
    [-1, 0, 0, 1, 0, 0, 0, 0, -1, 1, 0, 0, 0, 0, -1],
  ];
  const columns = Array.from({ length: 15 }, (_, c) => frames.map((f) => f[c] as number));
  const solved = solveFrames(columns, 2, bones);

  it('puts the lowest foot on the ground: the root at the legs’ standing height', () => {
    const root = solveRootM(solved, shape, true);
    // the pelvis rises 0.1 from the root and the thighs start 0.1 back down (their offset in
    // the pelvis's frame): the hips at the root, the feet a thigh and a shin below
    expect(root[2]).toBeCloseTo(0.45 + 0.43, 6);
    // kneeling: the knees (the shins' starts) touch the ground, the root a thigh above them
    expect(root[5]).toBeCloseTo(0.45, 6);
  });

  it('leaves the root where the rig puts it when switched off', () => {
    expect(Array.from(solveRootM(solved, shape, false))).toEqual([0, 0, 1, 0, 0, 1]);
  });
});
