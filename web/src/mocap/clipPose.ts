/**
 * An imported clip on the session's rig: a session bone mapped to clip joint j plays
 * R_global_from_limb(t) = W_j(t) · restLimbFrame(restDir_j), W_j the joint's world rotation from
 * its rest pose (global frame, z up). The time map takes session time to clip time.
 *
 * Python twin: server/accmocap/clips/mapping.py and export/skeleton.py rest_limb_frame
 * (shared/vectors/mocap.clip_bone_rotation).
 */

export interface ClipKeysData {
  fps: number;
  joints: readonly string[];
  restDirM: ArrayLike<number>; // 3 per joint
  quatXyzw: ArrayLike<number>; // 4 per joint per frame
}

/** A clip's session-bone poses, as SessionPlayer plays them. */
export interface ClipPose {
  fps: number; // frames per second of the clip
  frames: number;
  quat: Float32Array; // (x, y, z, w) at 4·(frame·bones + b), as Solved.quat
  timeMap: TimeMapData | null;
  beside: boolean; // on a second rig beside the take, or instead of it
}

export interface TimeMapData {
  take_t: readonly number[]; // s, on the take's clock
  source_t: readonly number[]; // s, on the clip's clock
}

/**
 * R_global_from_limb at rest (9, row-major) of a bone along dir (facing +x): z to the back for
 * a bone pointing up, to the front for one pointing down, up for a horizontal one.
 */
export function restLimbFrame(dx: number, dy: number, dz: number, out = new Float64Array(9)) {
  const n = Math.hypot(dx, dy, dz);
  const x0 = dx / n;
  const x1 = dy / n;
  const x2 = dz / n;
  let z0 = 0;
  let z2 = 1;
  if (x2 > 0.7) {
    z0 = -1;
    z2 = 0;
  } else if (x2 < -0.7) {
    z0 = 1;
    z2 = 0;
  }
  const d = z0 * x0 + z2 * x2;
  let a = z0 - x0 * d;
  let b = -x1 * d;
  let c = z2 - x2 * d;
  const m = Math.hypot(a, b, c);
  a /= m;
  b /= m;
  c /= m;
  // y = z × x
  const y0 = b * x2 - c * x1;
  const y1 = c * x0 - a * x2;
  const y2 = a * x1 - b * x0;
  out[0] = x0;
  out[1] = y0;
  out[2] = a;
  out[3] = x1;
  out[4] = y1;
  out[5] = b;
  out[6] = x2;
  out[7] = y2;
  out[8] = c;
  return out;
}

/** Quaternion (x, y, z, w) of a rotation matrix (9, row-major), into out at o. */
export function quatFromMatrix(R: ArrayLike<number>, out: Float32Array | Float64Array, o = 0) {
  const m00 = R[0] as number;
  const m01 = R[1] as number;
  const m02 = R[2] as number;
  const m10 = R[3] as number;
  const m11 = R[4] as number;
  const m12 = R[5] as number;
  const m20 = R[6] as number;
  const m21 = R[7] as number;
  const m22 = R[8] as number;
  const tr = m00 + m11 + m22;
  let x: number;
  let y: number;
  let z: number;
  let w: number;
  if (tr > 0) {
    const s = 0.5 / Math.sqrt(tr + 1);
    w = 0.25 / s;
    x = (m21 - m12) * s;
    y = (m02 - m20) * s;
    z = (m10 - m01) * s;
  } else if (m00 > m11 && m00 > m22) {
    const s = 2 * Math.sqrt(1 + m00 - m11 - m22);
    w = (m21 - m12) / s;
    x = 0.25 * s;
    y = (m01 + m10) / s;
    z = (m02 + m20) / s;
  } else if (m11 > m22) {
    const s = 2 * Math.sqrt(1 + m11 - m00 - m22);
    w = (m02 - m20) / s;
    x = (m01 + m10) / s;
    y = 0.25 * s;
    z = (m12 + m21) / s;
  } else {
    const s = 2 * Math.sqrt(1 + m22 - m00 - m11);
    w = (m10 - m01) / s;
    x = (m02 + m20) / s;
    y = (m12 + m21) / s;
    z = 0.25 * s;
  }
  out[o] = x;
  out[o + 1] = y;
  out[o + 2] = z;
  out[o + 3] = w;
}

/** Hamilton product a · b of (x, y, z, w) quaternions, into out at o. */
function quatMul(
  a: ArrayLike<number>,
  ao: number,
  b: ArrayLike<number>,
  out: Float32Array,
  o: number,
) {
  const ax = a[ao] as number;
  const ay = a[ao + 1] as number;
  const az = a[ao + 2] as number;
  const aw = a[ao + 3] as number;
  const bx = b[0] as number;
  const by = b[1] as number;
  const bz = b[2] as number;
  const bw = b[3] as number;
  out[o] = aw * bx + ax * bw + ay * bz - az * by;
  out[o + 1] = aw * by - ax * bz + ay * bw + az * bx;
  out[o + 2] = aw * bz + ax * by - ay * bx + az * bw;
  out[o + 3] = aw * bw - ax * bx - ay * by - az * bz;
}

/**
 * Per clip frame, the session bones' R_global_from_limb as (x, y, z, w) at 4·(frame·B + b), the
 * layout of Solved.quat; a bone no joint drives stays at rest (the identity, as an unassigned
 * bone in the viewport). boneMap: clip joint → session bone.
 */
export function clipBoneQuats(
  keys: ClipKeysData,
  boneMap: Readonly<Record<string, string>>,
  bones: readonly string[],
): { frames: number; quat: Float32Array } {
  const J = keys.joints.length;
  const B = bones.length;
  const frames = J ? Math.floor(keys.quatXyzw.length / (4 * J)) : 0;
  const quat = new Float32Array(frames * B * 4);
  for (let i = 0; i < frames * B; i++) quat[4 * i + 3] = 1;
  const R = new Float64Array(9);
  const qRest = new Float64Array(4);
  keys.joints.forEach((joint, j) => {
    const b = bones.indexOf(boneMap[joint] ?? '');
    if (b < 0) return;
    restLimbFrame(
      keys.restDirM[3 * j] as number,
      keys.restDirM[3 * j + 1] as number,
      keys.restDirM[3 * j + 2] as number,
      R,
    );
    quatFromMatrix(R, qRest);
    for (let f = 0; f < frames; f++)
      quatMul(keys.quatXyzw, 4 * (f * J + j), qRest, quat, 4 * (f * B + b));
  });
  return { frames, quat };
}

/** Clip time (s) at session time tS: through the time map, else the take's time from its start. */
export function clipTime(
  map: TimeMapData | null | undefined,
  tS: number,
  takeStartS: number,
): number {
  if (!map || map.take_t.length === 0) return tS - takeStartS;
  const x = map.take_t;
  const y = map.source_t;
  const n = x.length;
  if (n === 1 || tS <= (x[0] as number)) return y[0] as number;
  if (tS >= (x[n - 1] as number)) return y[n - 1] as number;
  let lo = 0;
  let hi = n - 1;
  while (hi - lo > 1) {
    const mid = (lo + hi) >> 1;
    if ((x[mid] as number) <= tS) lo = mid;
    else hi = mid;
  }
  const x0 = x[lo] as number;
  const s = (tS - x0) / ((x[lo + 1] as number) - x0);
  return (y[lo] as number) + s * ((y[lo + 1] as number) - (y[lo] as number));
}
