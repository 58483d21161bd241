/**
 * Orientation of a limb from its gravity reading, and the twist only a person can supply
 * (DESIGN.md section 2, item 3). R_global_from_limb is the shortest rotation taking a_limb to
 * ĝ = (0, 0, −1), written `cos t·I + sin t·[n]× + (1 − cos t)·n nᵀ` with the horizontal axis
 * n = (−u_y, u_x, 0) / |(u_x, u_y)|: no 1 / (1 + cos t), so it stays exact up to the antipode; at
 * the antipode itself (any horizontal axis is shortest) n = (1, 0, 0), which keeps the bone's
 * heading. A zero reading has no direction: the identity (its reliability is 0). The twist:
 * `Rz(θ) · R_global_from_limb`.
 *
 * Python twin: server/accmocap/mocap/orientation.py (shared/vectors/mocap.global_from_limb).
 */
import { applyTo, type Mat3 } from './mat3';

/** R_global_from_limb (row-major, into out at offset) from a_limb (any unit) and twist θ. */
export function globalFromLimb(
  ax: number,
  ay: number,
  az: number,
  twistRad: number,
  out: Float64Array,
  offset = 0,
): Float64Array {
  const norm = Math.hypot(ax, ay, az);
  let c = 1;
  let s = 0;
  let nx = 1;
  let ny = 0;
  if (norm > 0) {
    const ux = ax / norm;
    const uy = ay / norm;
    s = Math.hypot(ux, uy);
    c = -az / norm;
    if (s > 0) {
      nx = -uy / s;
      ny = ux / s;
    }
  }
  const k = 1 - c;
  const r00 = c + k * nx * nx;
  const r01 = k * nx * ny;
  const r02 = s * ny;
  const r10 = r01;
  const r11 = c + k * ny * ny;
  const r12 = -s * nx;
  const o = offset;
  if (twistRad === 0) {
    out[o] = r00;
    out[o + 1] = r01;
    out[o + 2] = r02;
    out[o + 3] = r10;
    out[o + 4] = r11;
    out[o + 5] = r12;
  } else {
    const ct = Math.cos(twistRad);
    const st = Math.sin(twistRad);
    out[o] = ct * r00 - st * r10;
    out[o + 1] = ct * r01 - st * r11;
    out[o + 2] = ct * r02 - st * r12;
    out[o + 3] = st * r00 + ct * r10;
    out[o + 4] = st * r01 + ct * r11;
    out[o + 5] = st * r02 + ct * r12;
  }
  out[o + 6] = -s * ny;
  out[o + 7] = s * nx;
  out[o + 8] = c;
  return out;
}

/**
 * The same rotation as a unit quaternion (x, y, z, w) into out at offset, twist included:
 * q = qz(θ) · q_shortest. For the rig (three.js takes quaternions); float32 is plenty there.
 */
export function globalFromLimbQuaternion(
  ax: number,
  ay: number,
  az: number,
  twistRad: number,
  out: Float32Array | Float64Array,
  offset = 0,
): void {
  // Math.sqrt, not Math.hypot (several times slower in V8): this is the solver's inner loop;
  // hypot only where the squares could underflow
  const hh = ax * ax + ay * ay;
  const nonzero = hh + az * az > 1e-280 || Math.hypot(ax, ay, az) > 0;
  let half = 0; // half the angle to ĝ
  let nx = 1;
  let ny = 0;
  if (nonzero) {
    const h = hh > 1e-280 ? Math.sqrt(hh) : Math.hypot(ax, ay);
    half = 0.5 * Math.atan2(h, -az);
    if (h > 0) {
      nx = -ay / h;
      ny = ax / h;
    }
  }
  const sh = Math.sin(half);
  const qx = nx * sh;
  const qy = ny * sh;
  const qw = Math.cos(half);
  const ht = 0.5 * twistRad;
  const zs = Math.sin(ht);
  const zc = Math.cos(ht);
  // (0, 0, zs, zc) · (qx, qy, 0, qw)
  out[offset] = zc * qx - zs * qy;
  out[offset + 1] = zc * qy + zs * qx;
  out[offset + 2] = zs * qw;
  out[offset + 3] = zc * qw;
}

/** a_limb = R_limb_from_sensor · a_sensor, into out at offset. */
export function limbReading(
  R: Mat3 | ArrayLike<number>,
  x: number,
  y: number,
  z: number,
  out: Float64Array,
  offset = 0,
): Float64Array {
  return applyTo(R, x, y, z, out, offset);
}
