/**
 * The skeleton as three.js objects, posed from solved frames (DESIGN.md section 2, items 3-4):
 * each bone a box along its limb x axis, rotated by R_global_from_limb with its joint's twist,
 * placed by the chain. The world is the method's global frame (z up); the camera's up is +z.
 */
import {
  BoxGeometry,
  Color,
  Group,
  Mesh,
  MeshStandardMaterial,
  SphereGeometry,
  Vector3,
} from 'three';
import type { ChainShape } from '../mocap/chain';
import { poseFrame } from './pose';

export interface RigSpec extends ChainShape {
  names: readonly string[];
  /** The lowest joint touches the ground, z = 0 (mocap/ground.ts); false: the root stays. */
  ground?: boolean;
}

const BONE_COLOR = new Color(0x4f7cff);
/** An imported clip's rig, shown beside the take's. */
export const CLIP_BONE_COLOR = new Color(0x3fbf7f);
const BONE_UNRELIABLE = new Color(0xff8a3d);

export class Rig extends Group {
  readonly spec: RigSpec;
  readonly bones: Mesh[] = [];
  readonly joints: Mesh[] = [];
  private readonly geometries: (BoxGeometry | SphereGeometry)[] = [];
  private readonly boneMaterial: MeshStandardMaterial;
  private readonly boneColor: Color;
  private readonly jointMaterial = new MeshStandardMaterial({ color: 0xdddddd, roughness: 0.4 });
  readonly R: Float64Array;
  readonly start: Float64Array;
  readonly end: Float64Array;

  constructor(spec: RigSpec, color: Color = BONE_COLOR) {
    super();
    this.boneColor = color;
    this.boneMaterial = new MeshStandardMaterial({ color, roughness: 0.6 });
    this.spec = spec;
    const B = spec.names.length;
    this.R = new Float64Array(9 * B);
    this.start = new Float64Array(3 * B);
    this.end = new Float64Array(3 * B);
    const jointGeometry = new SphereGeometry(0.03, 16, 12);
    this.geometries.push(jointGeometry);
    for (let b = 0; b < B; b++) {
      const L = spec.lengthM[b] as number;
      const thick = b === 0 && spec.parents[0] === -1 && L > 0.35 ? 0.12 : 0.045;
      const g = new BoxGeometry(L, thick, thick * 0.7);
      g.translate(L / 2, 0, 0); // from the joint along limb x
      this.geometries.push(g);
      const mesh = new Mesh(g, this.boneMaterial);
      mesh.name = spec.names[b] as string;
      this.bones.push(mesh);
      this.add(mesh);
      const joint = new Mesh(jointGeometry, this.jointMaterial);
      this.joints.push(joint);
      this.add(joint);
    }
  }

  /**
   * Pose from quaternions (x, y, z, w per bone at 4·(frame·B + b), without twist) and each
   * joint's twist in radians. Allocates nothing.
   */
  setPose(quat: Float32Array, frame: number, twistRad: ArrayLike<number>, reliable = true): void {
    poseFrame(quat, frame, twistRad, this.spec, Boolean(this.spec.ground), this);
    this.boneMaterial.color.copy(reliable ? this.boneColor : BONE_UNRELIABLE);
  }

  /** The joint (start) of bone b, into out. */
  jointPosition(b: number, out: Vector3): Vector3 {
    return out.set(
      this.start[3 * b] as number,
      this.start[3 * b + 1] as number,
      this.start[3 * b + 2] as number,
    );
  }

  /** Highlight one bone (sensor assignment: the limb being wiggled), or none. */
  highlight(b: number | null): void {
    this.bones.forEach((m, i) => {
      m.scale.setScalar(i === b ? 1.6 : 1);
    });
  }

  override dispose(): void {
    for (const g of this.geometries) g.dispose();
    this.boneMaterial.dispose();
    this.jointMaterial.dispose();
    this.removeFromParent();
  }
}
