/**
 * Mounting calibration, once per session (DESIGN.md section 2, item 2): from the readings a
 * (pose H) and b (pose V) of a still sensor and the gravity directions expected in the limb
 * frame in those poses, R_limb_from_sensor (the two-vector, TRIAD, problem). With the defaults
 * (pose H: limb z up, gravity (0, 0, −1); pose V: bone down, gravity (1, 0, 0)) and a ⊥ b this is
 * exactly `[b, −a×b, −a]ᵀ`. Measured a and b are never exactly perpendicular: both pairs are made
 * perpendicular symmetrically about their bisector, so the error is shared evenly; the angle
 * between a and b before that is the first quality figure.
 *
 * Python twin: server/accmocap/mocap/mounting.py (shared/vectors/mocap.limb_from_sensor).
 */
import type { Mat3 } from './mat3';

export type Vec3 = readonly [number, number, number];

export const POSE_H_GRAVITY_LIMB: Vec3 = [0, 0, -1];
export const POSE_V_GRAVITY_LIMB: Vec3 = [1, 0, 0];
/** Quality limits; a pose beyond them is asked for again. */
export const MAX_ANGLE_ERROR_DEG = 10; // degrees, |angle(a, b) − angle(expect_a, expect_b)|
export const MAX_POSE_STD_G = 0.03; // g, the most a held pose's readings may wander
export const MAX_MAGNITUDE_ERROR_G = 0.1; // g, | |mean| − 1 | of a held pose

const DEG_PER_RAD = 180 / Math.PI;
const _s = new Float64Array(9);
const _l = new Float64Array(9);

/** Orthonormal frame (columns m, d, m×d, stored row-major in out) from two directions. */
function pairFrame(
  u: ArrayLike<number>,
  v: ArrayLike<number>,
  what: string,
  out: Float64Array,
): void {
  const nu = Math.hypot(u[0] as number, u[1] as number, u[2] as number);
  const nv = Math.hypot(v[0] as number, v[1] as number, v[2] as number);
  if (!(nu > 0) || !(nv > 0) || !Number.isFinite(nu) || !Number.isFinite(nv)) {
    throw new Error(`${what} has no direction (a zero reading): is the sensor connected?`);
  }
  const ux = (u[0] as number) / nu;
  const uy = (u[1] as number) / nu;
  const uz = (u[2] as number) / nu;
  const vx = (v[0] as number) / nv;
  const vy = (v[1] as number) / nv;
  const vz = (v[2] as number) / nv;
  let mx = ux + vx;
  let my = uy + vy;
  let mz = uz + vz;
  let dx = ux - vx;
  let dy = uy - vy;
  let dz = uz - vz;
  const nm = Math.hypot(mx, my, mz);
  const nd = Math.hypot(dx, dy, dz);
  if (nm < 1e-9 || nd < 1e-9) {
    throw new Error(
      `${what}: the two poses read the same (or opposite) direction; hold the limb horizontal ` +
        'for the first pose and vertical for the second',
    );
  }
  mx /= nm;
  my /= nm;
  mz /= nm;
  const dm = dx * mx + dy * my + dz * mz;
  dx -= dm * mx;
  dy -= dm * my;
  dz -= dm * mz;
  const nd2 = Math.hypot(dx, dy, dz);
  dx /= nd2;
  dy /= nd2;
  dz /= nd2;
  const cx = my * dz - mz * dy;
  const cy = mz * dx - mx * dz;
  const cz = mx * dy - my * dx;
  out[0] = mx;
  out[1] = dx;
  out[2] = cx;
  out[3] = my;
  out[4] = dy;
  out[5] = cy;
  out[6] = mz;
  out[7] = dz;
  out[8] = cz;
}

/**
 * R_limb_from_sensor into `out` (row-major 3x3): takes a to expectA and b to expectB (exactly
 * when the angle between a and b is the expected one).
 * @throws Error (for a person) when a reading is zero or the two poses read the same direction
 */
export function limbFromSensor(
  a: ArrayLike<number>,
  b: ArrayLike<number>,
  expectA: ArrayLike<number> = POSE_H_GRAVITY_LIMB,
  expectB: ArrayLike<number> = POSE_V_GRAVITY_LIMB,
  out: Mat3 = new Float64Array(9),
): Mat3 {
  pairFrame(a, b, "the sensor's readings", _s);
  pairFrame(expectA, expectB, 'the expected gravity directions', _l);
  // out = L · Sᵀ
  for (let i = 0; i < 3; i++) {
    for (let j = 0; j < 3; j++) {
      out[3 * i + j] =
        (_l[3 * i] as number) * (_s[3 * j] as number) +
        (_l[3 * i + 1] as number) * (_s[3 * j + 1] as number) +
        (_l[3 * i + 2] as number) * (_s[3 * j + 2] as number);
    }
  }
  return out;
}

/** Angle between two vectors in degrees (atan2 form: accurate near 0 and 180). */
export function angleDeg(u: ArrayLike<number>, v: ArrayLike<number>): number {
  const ux = u[0] as number;
  const uy = u[1] as number;
  const uz = u[2] as number;
  const vx = v[0] as number;
  const vy = v[1] as number;
  const vz = v[2] as number;
  const cross = Math.hypot(uy * vz - uz * vy, uz * vx - ux * vz, ux * vy - uy * vx);
  return Math.atan2(cross, ux * vx + uy * vy + uz * vz) * DEG_PER_RAD;
}

/** One held pose; the field names are the stored document's (accmocap.session.document). */
export interface PoseStats {
  mean: [number, number, number]; // g
  std_g: number; // g, largest per-axis standard deviation over the pose
  magnitude_error_g: number; // g, | |mean| − 1 |
  samples: number;
}

/** Mean, stillness and magnitude of a held pose: xyz triples (x0, y0, z0, x1, ...) in g. */
export function poseStats(xyz: ArrayLike<number>): PoseStats {
  const n = Math.floor(xyz.length / 3);
  if (n === 0) throw new Error('a pose needs at least one frame: hold it still for a second');
  const sum = [0, 0, 0];
  for (let k = 0; k < 3; k++) {
    let acc = 0;
    for (let i = 0; i < n; i++) acc += xyz[3 * i + k] as number;
    sum[k] = acc / n;
  }
  const mean: [number, number, number] = [sum[0] as number, sum[1] as number, sum[2] as number];
  let std_g = 0;
  for (let k = 0; k < 3; k++) {
    let ss = 0;
    for (let i = 0; i < n; i++) {
      const d = (xyz[3 * i + k] as number) - (sum[k] as number);
      ss += d * d;
    }
    std_g = Math.max(std_g, Math.sqrt(ss / n));
  }
  const magnitude_error_g = Math.abs(Math.hypot(mean[0], mean[1], mean[2]) - 1);
  return { mean, std_g, magnitude_error_g, samples: n };
}

export type Rows3 = [Vec3Mut, Vec3Mut, Vec3Mut];
type Vec3Mut = [number, number, number];

/**
 * One sensor's mounting calibration, in the one shape both twins and the stored session
 * document use (Python: MountingCalibration.to_dict(); accmocap.session.document).
 */
export interface MountingCalibration {
  R_limb_from_sensor: Rows3; // three rows
  angle_ab_deg: number;
  angle_error_deg: number;
  pose_a: PoseStats;
  pose_b: PoseStats;
  expect_a: [number, number, number];
  expect_b: [number, number, number];
  problems: string[];
}

/** A row-major 3×3 as three rows (the stored form). */
export function toRows(R: ArrayLike<number>): Rows3 {
  const r = (i: number): Vec3Mut => [
    R[3 * i] as number,
    R[3 * i + 1] as number,
    R[3 * i + 2] as number,
  ];
  return [r(0), r(1), r(2)];
}

/** Three rows as a row-major 3×3 (the solver's form). */
export function fromRows(
  rows: readonly (readonly number[])[],
  out: Mat3 = new Float64Array(9),
): Mat3 {
  for (let i = 0; i < 3; i++) for (let j = 0; j < 3; j++) out[3 * i + j] = rows[i]?.[j] ?? NaN;
  return out;
}

/** How still the actor held the two poses: the larger pose spread, g (the wizard shows it). */
export function stillnessG(c: Pick<MountingCalibration, 'pose_a' | 'pose_b'>): number {
  return Math.max(c.pose_a.std_g, c.pose_b.std_g);
}

/** What is wrong with a calibration, for a person; empty when it is good. */
export function mountingProblems(c: Omit<MountingCalibration, 'problems'>): string[] {
  const out: string[] = [];
  if (c.angle_error_deg > MAX_ANGLE_ERROR_DEG) {
    out.push(
      `the two poses are ${c.angle_ab_deg.toFixed(0)} degrees apart, not ` +
        `${(c.angle_ab_deg - c.angle_error_deg).toFixed(0)}: hold them again, more exactly`,
    );
  }
  for (const [name, p] of [
    ['first', c.pose_a],
    ['second', c.pose_b],
  ] as const) {
    if (p.std_g > MAX_POSE_STD_G)
      out.push(`the ${name} pose was not still (${p.std_g.toFixed(3)} g): hold it again`);
    if (p.magnitude_error_g > MAX_MAGNITUDE_ERROR_G)
      out.push(
        `the ${name} pose reads ${p.magnitude_error_g.toFixed(2)} g off 1 g: is the sensor range-calibrated?`,
      );
  }
  return out;
}

/** The mounting calibration of one sensor from the frames (xyz triples, g) of its two poses. */
export function mountingCalibration(
  samplesA: ArrayLike<number>,
  samplesB: ArrayLike<number>,
  expectA: Vec3 = POSE_H_GRAVITY_LIMB,
  expectB: Vec3 = POSE_V_GRAVITY_LIMB,
): MountingCalibration {
  const pa = poseStats(samplesA);
  const pb = poseStats(samplesB);
  const R = limbFromSensor(pa.mean, pb.mean, expectA, expectB);
  const ab = angleDeg(pa.mean, pb.mean);
  const c = {
    R_limb_from_sensor: toRows(R),
    angle_ab_deg: ab,
    angle_error_deg: Math.abs(ab - angleDeg(expectA, expectB)),
    pose_a: pa,
    pose_b: pb,
    expect_a: [...expectA] as [number, number, number],
    expect_b: [...expectB] as [number, number, number],
  };
  return { ...c, problems: mountingProblems(c) };
}

// -- a calibration against its prompt -------------------------------------------------------
// Two still poses fix R_limb_from_sensor whatever the actor really did: a torso held like a
// hanging arm for "Stand upright" calibrates green and comes out upside down (issue 12). What
// gives it away is the take: a torso or pelvis stands upright in almost every frame an actor
// records, so a calibration under which it points downward in most frames is refused.
export const HANGING_BELOW_DEG = 30; // degrees below the horizontal: the bone reads as hanging
export const MAX_HANGING_FRACTION = 0.5; // of the frames, for a bone whose pose V is upright

/** Whether pose V stands the bone upright (gravity along −x in the limb frame). */
export function promptedUpright(expectB: Vec3): boolean {
  return expectB[0] < -0.5;
}

/**
 * The fraction of frames in which the bone under this calibration (R: 9, row-major) points
 * more than HANGING_BELOW_DEG below the horizontal; x, y, z: the sensor's n frames in g.
 */
export function hangingFraction(
  R: ArrayLike<number>,
  x: ArrayLike<number>,
  y: ArrayLike<number>,
  z: ArrayLike<number>,
  n: number,
): number {
  const limit = Math.sin(HANGING_BELOW_DEG / DEG_PER_RAD);
  const r0 = R[0] as number;
  const r1 = R[1] as number;
  const r2 = R[2] as number;
  let counted = 0;
  let hanging = 0;
  for (let i = 0; i < n; i++) {
    const vx = x[i] as number;
    const vy = y[i] as number;
    const vz = z[i] as number;
    const norm = Math.hypot(vx, vy, vz);
    if (!(norm > 0)) continue;
    counted++;
    if ((r0 * vx + r1 * vy + r2 * vz) / norm > limit) hanging++;
  }
  return counted ? hanging / counted : 0;
}

/** The sentence refusing a calibration whose upright bone reads as hanging, or null. */
export function hangingProblem(bone: string, expectB: Vec3, fraction: number): string | null {
  if (!promptedUpright(expectB) || fraction <= MAX_HANGING_FRACTION) return null;
  const label = bone.replaceAll('_', ' ');
  return (
    `the ${label} reads as hanging in ${(fraction * 100).toFixed(0)} % of the take: stand ` +
    'upright for this pose and calibrate it again'
  );
}
