/**
 * The pose step both figures share (Rig.ts, the sticks; Mannequin.ts, the mannequin): one
 * frame's solved quaternions (x, y, z, w per bone at 4·(frame·B + b), without twist) with each
 * joint's twist about the vertical, onto the bones' objects, their R_global_from_limb (row-major,
 * 9 per bone) for the chain, the chain's joint positions, and the bones and joint balls placed
 * there. Allocates nothing.
 */
import { Quaternion, Vector3, type Object3D } from 'three';
import { chainPositions, type ChainShape } from '../mocap/chain';
import { ground } from '../mocap/ground';
import { quatToMatrix } from '../mocap/mat3';

const _q = new Quaternion();
const _qa = new Float64Array(4);
const _qz = new Quaternion();
const _z = new Vector3(0, 0, 1);

export interface PoseTargets {
  bones: readonly Object3D[];
  joints: readonly Object3D[];
  R: Float64Array; // 9 per bone, written
  start: Float64Array; // 3 per bone (m), written: each bone's joint
  end: Float64Array; // 3 per bone (m), written
}

export function poseFrame(
  quat: Float32Array,
  frame: number,
  twistRad: ArrayLike<number>,
  shape: ChainShape,
  groundContact: boolean,
  out: PoseTargets,
): void {
  const { bones, joints, R, start, end } = out;
  const B = bones.length;
  const base = 4 * frame * B;
  for (let b = 0; b < B; b++) {
    const o = base + 4 * b;
    _q.set(quat[o] as number, quat[o + 1] as number, quat[o + 2] as number, quat[o + 3] as number);
    const theta = twistRad[b] as number;
    if (theta !== 0) {
      _qz.setFromAxisAngle(_z, theta);
      _q.premultiply(_qz);
    }
    (bones[b] as Object3D).quaternion.copy(_q);
    _qa[0] = _q.x;
    _qa[1] = _q.y;
    _qa[2] = _q.z;
    _qa[3] = _q.w;
    quatToMatrix(_qa, 0, R, 9 * b);
  }
  chainPositions(R, shape, start, end);
  if (groundContact) ground(start, end, B);
  for (let b = 0; b < B; b++) {
    const s = 3 * b;
    const px = start[s] as number;
    const py = start[s + 1] as number;
    const pz = start[s + 2] as number;
    (bones[b] as Object3D).position.set(px, py, pz);
    (joints[b] as Object3D).position.set(px, py, pz);
  }
}
