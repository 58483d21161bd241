/**
 * Chain positions (DESIGN.md section 2, item 4): a bone starts at its parent's end (or the root)
 * plus an offset in the parent's limb frame and ends `length_m` along its own limb x axis (the
 * first column of R_global_from_limb). Each bone is measured on its own: errors never accumulate.
 *
 * Python twin: server/accmocap/mocap/chain.py (shared/vectors/mocap.chain_positions).
 */

export interface ChainShape {
  parents: readonly number[]; // parents[i] < i, or −1 for a root bone
  lengthM: ArrayLike<number>; // m
  offsetM: ArrayLike<number>; // 3 per bone, m, in the parent's limb frame (global for a root)
  rootM: ArrayLike<number>; // 3, m
}

/**
 * Start and end positions (3 per bone, m) of one frame's bones from their rotations R (9 per
 * bone, row-major), into start and end. Allocates nothing.
 */
export function chainPositions(
  R: ArrayLike<number>,
  shape: ChainShape,
  start: Float64Array,
  end: Float64Array,
  rOffset = 0,
): void {
  const { parents, lengthM, offsetM, rootM } = shape;
  for (let i = 0; i < parents.length; i++) {
    const p = parents[i] as number;
    const ox = offsetM[3 * i] as number;
    const oy = offsetM[3 * i + 1] as number;
    const oz = offsetM[3 * i + 2] as number;
    if (p < 0) {
      start[3 * i] = (rootM[0] as number) + ox;
      start[3 * i + 1] = (rootM[1] as number) + oy;
      start[3 * i + 2] = (rootM[2] as number) + oz;
    } else {
      const r = rOffset + 9 * p;
      start[3 * i] =
        (end[3 * p] as number) +
        (R[r] as number) * ox +
        (R[r + 1] as number) * oy +
        (R[r + 2] as number) * oz;
      start[3 * i + 1] =
        (end[3 * p + 1] as number) +
        (R[r + 3] as number) * ox +
        (R[r + 4] as number) * oy +
        (R[r + 5] as number) * oz;
      start[3 * i + 2] =
        (end[3 * p + 2] as number) +
        (R[r + 6] as number) * ox +
        (R[r + 7] as number) * oy +
        (R[r + 8] as number) * oz;
    }
    const r = rOffset + 9 * i;
    const L = lengthM[i] as number;
    end[3 * i] = (start[3 * i] as number) + L * (R[r] as number);
    end[3 * i + 1] = (start[3 * i + 1] as number) + L * (R[r + 3] as number);
    end[3 * i + 2] = (start[3 * i + 2] as number) + L * (R[r + 6] as number);
  }
}
