/**
 * A twist handle: a ring about the global vertical at a joint, with a knob at the joint's
 * current twist. Dragging it (Viewport does the picking) keys the twist θ at the current time
 * (DESIGN.md section 2, item 3: rotation about the vertical is unobservable). The drawn ring is
 * thin; an invisible, fatter ring around it (GRAB_TUBE_M) is what the pointer hits, so the
 * whole ring grabs, not only the knob (issue 12: a drag on the ring's middle orbited the camera).
 */
import { Group, Mesh, MeshBasicMaterial, SphereGeometry, TorusGeometry, Vector3 } from 'three';

const RADIUS_M = 0.11;
const GRAB_TUBE_M = 0.03; // m, the hit ring's tube radius: about 10 px at the default view

export class TwistHandle extends Group {
  readonly bone: number;
  readonly ring: Mesh;
  /** The invisible hit target around the ring (picking only). */
  readonly grab: Mesh;
  private readonly knob: Mesh;
  private readonly grabGeometry = new TorusGeometry(RADIUS_M, GRAB_TUBE_M, 8, 64);
  private readonly grabMaterial = new MeshBasicMaterial({
    transparent: true,
    opacity: 0,
    depthWrite: false,
    colorWrite: false,
  });
  private readonly ringGeometry = new TorusGeometry(RADIUS_M, 0.007, 8, 64);
  private readonly knobGeometry = new SphereGeometry(0.018, 12, 8);
  private readonly material = new MeshBasicMaterial({ color: 0x2ec27e });
  private readonly activeMaterial = new MeshBasicMaterial({ color: 0xffd60a });

  constructor(bone: number) {
    super();
    this.bone = bone;
    // TorusGeometry lies in the xy plane, its axis along z: the global vertical
    this.ring = new Mesh(this.ringGeometry, this.material);
    this.ring.userData.twistHandle = this;
    this.knob = new Mesh(this.knobGeometry, this.material);
    this.knob.userData.twistHandle = this;
    this.grab = new Mesh(this.grabGeometry, this.grabMaterial);
    this.grab.userData.twistHandle = this;
    this.add(this.ring, this.knob, this.grab);
  }

  /** Place at the joint and show the twist. */
  update(joint: Vector3, twistRad: number): void {
    this.position.copy(joint);
    this.knob.position.set(RADIUS_M * Math.cos(twistRad), RADIUS_M * Math.sin(twistRad), 0);
  }

  /** A point on the ring (world), for tests and touch hints: where the knob would be at angle. */
  ringPoint(angleRad: number, out: Vector3): Vector3 {
    return out
      .set(RADIUS_M * Math.cos(angleRad), RADIUS_M * Math.sin(angleRad), 0)
      .add(this.position);
  }

  setActive(active: boolean): void {
    const m = active ? this.activeMaterial : this.material;
    this.ring.material = m;
    this.knob.material = m;
  }

  override dispose(): void {
    this.ringGeometry.dispose();
    this.grabGeometry.dispose();
    this.grabMaterial.dispose();
    this.knobGeometry.dispose();
    this.material.dispose();
    this.activeMaterial.dispose();
    this.removeFromParent();
  }
}
