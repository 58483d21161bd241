/**
 * 3x3 rotation matrices as 9 numbers, row-major (r00, r01, r02, r10, ...), in Float64Arrays.
 * Every function writes into an `out` the caller owns, so nothing allocates per frame.
 */

export type Mat3 = Float64Array;

export function mat3(): Mat3 {
  return new Float64Array(9);
}

export function setIdentity(out: Mat3): Mat3 {
  out.fill(0);
  out[0] = 1;
  out[4] = 1;
  out[8] = 1;
  return out;
}

/** out = a · b (out may alias neither). */
export function multiply(a: Mat3, b: Mat3, out: Mat3): Mat3 {
  for (let i = 0; i < 3; i++) {
    const a0 = a[3 * i] as number;
    const a1 = a[3 * i + 1] as number;
    const a2 = a[3 * i + 2] as number;
    for (let j = 0; j < 3; j++) {
      out[3 * i + j] =
        a0 * (b[j] as number) + a1 * (b[3 + j] as number) + a2 * (b[6 + j] as number);
    }
  }
  return out;
}

/** out = R · (x, y, z); out is 3 numbers at `offset`. */
export function applyTo(
  R: Mat3 | ArrayLike<number>,
  x: number,
  y: number,
  z: number,
  out: Float64Array,
  offset = 0,
): Float64Array {
  out[offset] = (R[0] as number) * x + (R[1] as number) * y + (R[2] as number) * z;
  out[offset + 1] = (R[3] as number) * x + (R[4] as number) * y + (R[5] as number) * z;
  out[offset + 2] = (R[6] as number) * x + (R[7] as number) * y + (R[8] as number) * z;
  return out;
}

/** R (9, row-major) of a unit quaternion (x, y, z, w) at q[o], into R at r. */
export function quatToMatrix(
  q: ArrayLike<number>,
  o: number,
  R: Float64Array | number[],
  r: number,
): void {
  const x = q[o] as number;
  const y = q[o + 1] as number;
  const z = q[o + 2] as number;
  const w = q[o + 3] as number;
  R[r] = 1 - 2 * (y * y + z * z);
  R[r + 1] = 2 * (x * y - z * w);
  R[r + 2] = 2 * (x * z + y * w);
  R[r + 3] = 2 * (x * y + z * w);
  R[r + 4] = 1 - 2 * (x * x + z * z);
  R[r + 5] = 2 * (y * z - x * w);
  R[r + 6] = 2 * (x * z - y * w);
  R[r + 7] = 2 * (y * z + x * w);
  R[r + 8] = 1 - 2 * (x * x + y * y);
}
