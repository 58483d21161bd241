/**
 * A scene's state per frame as one Float32Array, to draw it in another thread (issue 15: the
 * review page draws in a worker through an OffscreenCanvas, so the main thread no longer waits
 * for the rasteriser). Both threads build the same scene from the same inputs (stage.ts, the
 * Mannequin from its spec), so their objects match in traversal order; the main thread poses,
 * follows and orbits as before, then `pack`s what the renderer reads: the camera's matrices,
 * every object's world matrix and visibility, the instanced meshes' matrices and the materials'
 * colour and opacity (a mesh's own, and those in its `userData.mirrorMaterials`). The worker
 * `apply`s it and renders without recomputing any matrix.
 *
 * Layout: [objects, materials, instanced floats, camera world (16), camera projection (16),
 * then per object world (16) + visible, per instanced mesh its count · 16 matrices, per material
 * r, g, b, opacity, visible].
 */
import {
  InstancedMesh,
  Mesh,
  type Camera,
  type Color,
  type Material,
  type Object3D,
  type Scene,
} from 'three';

const HEAD = 3 + 32;
const PER_OBJECT = 17;
const PER_MATERIAL = 5;

interface Layout {
  objects: Object3D[];
  instanced: InstancedMesh[];
  materials: Material[];
  instanceFloats: number;
}

function layoutOf(scene: Scene): Layout {
  const objects: Object3D[] = [];
  const instanced: InstancedMesh[] = [];
  const materials: Material[] = [];
  const seen = new Set<Material>();
  let instanceFloats = 0;
  scene.traverse((o) => {
    objects.push(o);
    if (o instanceof InstancedMesh) {
      instanced.push(o);
      instanceFloats += o.instanceMatrix.array.length;
    }
    const m = (o as Mesh).material as Material | Material[] | undefined;
    // and the materials an object draws with by other means (the Mannequin's body: its tones,
    // whose colours it copies into its vertices)
    const extra = (o.userData.mirrorMaterials as Material[] | undefined) ?? [];
    for (const x of [...(Array.isArray(m) ? m : m ? [m] : []), ...extra])
      if (!seen.has(x)) {
        seen.add(x);
        materials.push(x);
      }
  });
  return { objects, instanced, materials, instanceFloats };
}

function colorOf(m: Material): Color | null {
  return (m as Material & { color?: Color }).color ?? null;
}

export class SceneMirror {
  private layout: Layout;

  constructor(
    readonly scene: Scene,
    readonly camera: Camera,
  ) {
    this.layout = layoutOf(scene);
  }

  /** Read the scene's objects again (after one was added or removed). */
  refresh(): void {
    this.layout = layoutOf(this.scene);
  }

  /** Floats in a packet of this scene. */
  get length(): number {
    const l = this.layout;
    return (
      HEAD + PER_OBJECT * l.objects.length + l.instanceFloats + PER_MATERIAL * l.materials.length
    );
  }

  /**
   * The scene as it would be drawn now, into `out` (or a new array when it is too short):
   * world matrices are brought up to date first, as the renderer would.
   */
  pack(out?: Float32Array): Float32Array {
    const { objects, instanced, materials, instanceFloats } = this.layout;
    const buf = out && out.length >= this.length ? out : new Float32Array(this.length);
    this.scene.updateMatrixWorld();
    if (this.camera.parent === null) this.camera.updateMatrixWorld();
    buf[0] = objects.length;
    buf[1] = materials.length;
    buf[2] = instanceFloats;
    buf.set(this.camera.matrixWorld.elements, 3);
    buf.set(this.camera.projectionMatrix.elements, 19);
    let at = HEAD;
    for (const o of objects) {
      buf.set(o.matrixWorld.elements, at);
      buf[at + 16] = o.visible ? 1 : 0;
      at += PER_OBJECT;
    }
    for (const m of instanced) {
      buf.set(m.instanceMatrix.array, at);
      at += m.instanceMatrix.array.length;
    }
    for (const m of materials) {
      const c = colorOf(m);
      buf[at] = c?.r ?? 0;
      buf[at + 1] = c?.g ?? 0;
      buf[at + 2] = c?.b ?? 0;
      buf[at + 3] = m.opacity;
      buf[at + 4] = m.visible ? 1 : 0;
      at += PER_MATERIAL;
    }
    return buf;
  }

  /**
   * Make this scene what `packet` says (the renderer then recomputes nothing: the scene's and
   * camera's automatic matrix updates are off). False when the packet is of another scene.
   */
  apply(packet: Float32Array): boolean {
    const { objects, instanced, materials, instanceFloats } = this.layout;
    if (
      packet[0] !== objects.length ||
      packet[1] !== materials.length ||
      packet[2] !== instanceFloats ||
      packet.length < this.length
    )
      return false;
    const cam = this.camera;
    cam.matrixAutoUpdate = false;
    cam.matrixWorldAutoUpdate = false;
    cam.matrixWorld.fromArray(packet, 3);
    cam.matrixWorldInverse.copy(cam.matrixWorld).invert();
    cam.projectionMatrix.fromArray(packet, 19);
    cam.projectionMatrixInverse.copy(cam.projectionMatrix).invert();
    this.scene.matrixWorldAutoUpdate = false;
    let at = HEAD;
    for (const o of objects) {
      o.matrixAutoUpdate = false;
      o.matrixWorldAutoUpdate = false;
      o.matrixWorld.fromArray(packet, at);
      o.visible = packet[at + 16] === 1;
      at += PER_OBJECT;
    }
    for (const m of instanced) {
      const a = m.instanceMatrix.array;
      a.set(packet.subarray(at, at + a.length));
      m.instanceMatrix.needsUpdate = true;
      at += a.length;
    }
    for (const m of materials) {
      colorOf(m)?.setRGB(packet[at] as number, packet[at + 1] as number, packet[at + 2] as number);
      m.opacity = packet[at + 3] as number;
      m.visible = packet[at + 4] === 1;
      at += PER_MATERIAL;
    }
    return true;
  }
}
