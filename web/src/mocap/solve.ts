/**
 * The batch solver: a recording's frames (in g) to every bone's orientation, as fast as the
 * browser allows (one hour, 216 000 frames, in well under a second; web/bench/solve-speed.ts).
 * Per bone: its sensor's three columns, optionally low-pass filtered (zero-phase: a recording),
 * turned into the limb frame by the bone's R_limb_from_sensor, then the shortest rotation to
 * gravity as a quaternion (DESIGN.md section 2, items 3 and 5). The twist is not in the result:
 * it is keyed while playing, and applied per displayed frame (orientation.ts).
 */
import { NOMINAL_CYCLE_HZ } from '../dsp/signal';
import { chainPositions, type ChainShape } from './chain';
import { ground } from './ground';
import { quatToMatrix } from './mat3';
import { globalFromLimbQuaternion } from './orientation';
import { reliability } from './reliability';
import { lowpassZeroPhase } from './smoothing';

export interface SolveBone {
  sensor: number; // 0..4: which sensor's columns; −1: none (the bone stays at rest)
  R_limb_from_sensor: ArrayLike<number>; // 9, row-major
}

/**
 * The per-frame step, shared by the batch solver and the live one (liveSolver.ts): one bone's
 * sensor reading (g) into the limb frame by R_limb_from_sensor (9, row-major), then the
 * shortest rotation to gravity as a quaternion (x, y, z, w) into out at offset, no twist.
 */
export function boneQuaternion(
  R: ArrayLike<number>,
  sx: number,
  sy: number,
  sz: number,
  out: Float32Array | Float64Array,
  offset: number,
): void {
  globalFromLimbQuaternion(
    (R[0] as number) * sx + (R[1] as number) * sy + (R[2] as number) * sz,
    (R[3] as number) * sx + (R[4] as number) * sy + (R[5] as number) * sz,
    (R[6] as number) * sx + (R[7] as number) * sy + (R[8] as number) * sz,
    0,
    out,
    offset,
  );
}

export interface SolveOptions {
  cutoffHz?: number | null; // Hz; null: no smoothing
  frameHz?: number; // Hz, for the filter: the frames' measured rate (default: the nominal one)
}

export interface Solved {
  n: number;
  bones: number;
  /** (x, y, z, w) per frame per bone: frame i, bone b at 4·(i·bones + b). */
  quat: Float32Array;
  /** Per frame: the least reliable of the bones' sensors, 0..1. */
  reliability: Float32Array;
}

/**
 * columns[3·s + k]: sensor s, axis k, n values in g. Allocates the result and, when smoothing,
 * three Float64Arrays of n per bone; nothing per frame.
 */
export function solveFrames(
  columns: readonly ArrayLike<number>[],
  n: number,
  bones: readonly SolveBone[],
  options: SolveOptions = {},
): Solved {
  const B = bones.length;
  const quat = new Float32Array(n * B * 4);
  const rel = new Float32Array(n).fill(1);
  const cutoff = options.cutoffHz ?? null;
  const frameHz = options.frameHz ?? NOMINAL_CYCLE_HZ;
  const x = new Float64Array(n);
  const y = new Float64Array(n);
  const z = new Float64Array(n);
  for (let b = 0; b < B; b++) {
    const bone = bones[b] as SolveBone;
    if (bone.sensor < 0) {
      for (let i = 0; i < n; i++) quat[4 * (i * B + b) + 3] = 1;
      continue;
    }
    const cx = columns[3 * bone.sensor];
    const cy = columns[3 * bone.sensor + 1];
    const cz = columns[3 * bone.sensor + 2];
    if (!cx || !cy || !cz) throw new RangeError(`bone ${b}: no columns for sensor ${bone.sensor}`);
    for (let i = 0; i < n; i++) {
      const vx = cx[i] as number;
      const vy = cy[i] as number;
      const vz = cz[i] as number;
      const r = reliability(vx, vy, vz);
      if (r < (rel[i] as number)) rel[i] = r;
      x[i] = vx;
      y[i] = vy;
      z[i] = vz;
    }
    if (cutoff !== null && n > 0) {
      lowpassZeroPhase(x, cutoff, frameHz, n);
      lowpassZeroPhase(y, cutoff, frameHz, n);
      lowpassZeroPhase(z, cutoff, frameHz, n);
    }
    const R = bone.R_limb_from_sensor;
    for (let i = 0; i < n; i++) {
      boneQuaternion(R, x[i] as number, y[i] as number, z[i] as number, quat, 4 * (i * B + b));
    }
  }
  return { n, bones: B, quat, reliability: rel };
}

/**
 * Frames the zero-phase low-pass needs on each side of a range so that solving the range alone
 * gives what solving the whole take gives (its transient has decayed below float precision):
 * eight periods of the cut-off (about 35 of the filter's time constants), at least 32 frames.
 */
export function settleFrames(options: SolveOptions): number {
  const cutoff = options.cutoffHz ?? null;
  if (cutoff === null || !(cutoff > 0)) return 0;
  return Math.max(32, Math.ceil((8 * (options.frameHz ?? NOMINAL_CYCLE_HZ)) / cutoff));
}

/**
 * Frames from .. to − 1 of a take of which the first `known` frames have arrived, solved into
 * `out` (allocated for the whole take), for a take loaded range by range: the filter warms up
 * on settleFrames() known frames either side, so each frame comes out as in a whole solve,
 * except within settleFrames() of the last known frame (solve that stretch again when the next
 * range arrives: from = previous known − settleFrames()). Allocates the range's solve.
 */
export function solveRangeInto(
  columns: readonly Float32Array[],
  known: number,
  bones: readonly SolveBone[],
  options: SolveOptions,
  out: Solved,
  from: number,
  to: number,
): void {
  const a = Math.max(0, from);
  const b = Math.min(to, known, out.n);
  if (b <= a) return;
  const m = settleFrames(options);
  const s = Math.max(0, a - m);
  const e = Math.min(known, b + m);
  const part = solveFrames(
    columns.map((c) => c.subarray(s, e)),
    e - s,
    bones,
    options,
  );
  const B = out.bones;
  out.quat.set(part.quat.subarray(4 * B * (a - s), 4 * B * (b - s)), 4 * B * a);
  out.reliability.set(part.reliability.subarray(a - s, b - s), a);
}

/**
 * The root's position per frame (3 per frame, m): the rig's root, or, with ground contact
 * (mocap/ground.ts), raised or lowered so the lowest joint touches z = 0; what the viewport
 * shows and an export writes. Twist turns bones about the vertical, so it never moves a
 * joint's height: the untwisted solve is enough. Allocates the result and three small arrays.
 */
export function solveRootM(
  solved: Solved,
  shape: ChainShape,
  groundContact: boolean,
): Float32Array {
  const { n, bones: B, quat } = solved;
  const out = new Float32Array(3 * n);
  const R = new Float64Array(9 * B);
  const start = new Float64Array(3 * B);
  const end = new Float64Array(3 * B);
  const rx = shape.rootM[0] as number;
  const ry = shape.rootM[1] as number;
  const rz = shape.rootM[2] as number;
  for (let i = 0; i < n; i++) {
    let lift = 0;
    if (groundContact && B > 0) {
      for (let b = 0; b < B; b++) {
        const o = 4 * (i * B + b);
        // only the third row (z) of R matters for heights, but chainPositions reads all
        quatToMatrix(quat, o, R, 9 * b);
      }
      chainPositions(R, shape, start, end);
      lift = ground(start, end, B);
    }
    out[3 * i] = rx;
    out[3 * i + 1] = ry;
    out[3 * i + 2] = rz + lift;
  }
  return out;
}
