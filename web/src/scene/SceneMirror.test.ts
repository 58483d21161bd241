import {
  InstancedMesh,
  Mesh,
  MeshBasicMaterial,
  PerspectiveCamera,
  Scene,
  type Object3D,
} from 'three';
import { describe, expect, it } from 'vitest';
import { globalFromLimbQuaternion } from '../mocap/orientation';
import { Mannequin } from './Mannequin';
import { SceneMirror } from './SceneMirror';
import { buildStage } from './stage';

// the demo's rig: torso, a right arm with hand, a lone left upper arm (no sensor on the hand)
const spec = {
  names: ['torso', 'right_upper_arm', 'right_forearm', 'right_hand', 'left_upper_arm'],
  parents: [-1, 0, 1, 2, 0],
  lengthM: [0.5, 0.3, 0.27, 0.18, 0.3],
  offsetM: [0, 0, 0, 0, -0.18, 0, 0, 0, 0, 0, 0, 0, 0, 0.18, 0],
  rootM: [0, 0, 1],
};
const hasSensor = [true, true, true, false, true];

/** A view as the main thread and the worker each build it: the stage, the figure, a camera. */
function view() {
  const scene = new Scene();
  buildStage(scene);
  const figure = new Mannequin(spec, { hasSensor });
  scene.add(figure);
  const camera = new PerspectiveCamera(40, 1.4, 0.05, 100);
  return { scene, figure, camera, mirror: new SceneMirror(scene, camera) };
}

function objects(scene: Scene): Object3D[] {
  const out: Object3D[] = [];
  scene.traverse((o) => out.push(o));
  return out;
}

describe('SceneMirror', () => {
  it('gives the other thread’s scene the pose, camera, look and visibility of this one', () => {
    const main = view();
    const worker = view();
    const quat = new Float32Array(4 * 5);
    const readings = [
      [-1, 0, 0],
      [0.3, 0.2, -0.9],
      [0.9, -0.1, 0.2],
      [1, 0, 0],
      [0.2, 0.9, 0.1],
    ];
    readings.forEach(([x, y, z], b) => globalFromLimbQuaternion(x!, y!, z!, 0, quat, 4 * b));
    main.figure.setPose(quat, 0, [0.2, -1, 2.5, 0, 0.4], false); // unreliable: every limb tinted
    main.figure.showSensors(true, true);
    main.camera.position.set(2, -3, 1.5);
    main.camera.lookAt(0, 0, 1);
    const packet = main.mirror.pack();
    expect(packet.length).toBe(main.mirror.length);
    expect(packet.length).toBeLessThan(4096); // a few kilobytes a frame
    expect(worker.mirror.apply(packet)).toBe(true);

    const a = objects(main.scene);
    const b = objects(worker.scene);
    expect(b.length).toBe(a.length);
    let moved = 0;
    for (let i = 0; i < a.length; i++) {
      const x = a[i]!;
      const y = b[i]!;
      expect(y.type).toBe(x.type);
      expect(y.visible).toBe(x.visible);
      x.matrixWorld.elements.forEach((v, k) => expect(y.matrixWorld.elements[k]).toBeCloseTo(v, 5));
      if (!y.matrixWorld.equals(worker.figure.matrixWorld)) moved++;
      if (x instanceof Mesh) {
        const mx = x.material as MeshBasicMaterial;
        const my = (y as Mesh).material as MeshBasicMaterial;
        expect(my.color.getHex()).toBe(mx.color.getHex());
        expect(my.opacity).toBeCloseTo(mx.opacity, 6);
      }
      if (x instanceof InstancedMesh)
        expect(Array.from((y as InstancedMesh).instanceMatrix.array)).toEqual(
          Array.from(new Float32Array(x.instanceMatrix.array)),
        );
    }
    expect(moved).toBeGreaterThan(10); // the figure was posed, not left at rest
    // the figure's tones (the tint the body's vertices are coloured by) are the main thread's
    for (let k = 0; k < 5; k++) {
      const tinted = main.figure.drawnColors(k).map((c) => c.getHex());
      expect(worker.figure.drawnColors(k).map((c) => c.getHex())).toEqual(tinted);
      expect(tinted).not.toEqual(
        view()
          .figure.drawnColors(k)
          .map((c) => c.getHex()),
      );
    }
    // the renderer reads these and recomputes nothing
    expect(worker.scene.matrixWorldAutoUpdate).toBe(false);
    worker.camera.matrixWorld.elements.forEach((v, k) =>
      expect(v).toBeCloseTo(main.camera.matrixWorld.elements[k] as number, 5),
    );
    expect(
      worker.camera.matrixWorldInverse.clone().multiply(worker.camera.matrixWorld).elements[0],
    ).toBeCloseTo(1, 5);
    // the sensors and their gravity arrows were asked for: shown in the worker's figure too
    expect(worker.figure.sensors.filter((s) => s?.visible).length).toBe(4);
  });

  it('refuses a packet of another scene (the figures differ)', () => {
    const main = view();
    const other = new Scene();
    buildStage(other);
    other.add(
      new Mannequin({
        ...spec,
        names: spec.names.slice(0, 2),
        parents: [-1, 0],
        lengthM: [0.5, 0.3],
        offsetM: spec.offsetM.slice(0, 6),
      }),
    );
    const mirror = new SceneMirror(other, new PerspectiveCamera());
    expect(mirror.apply(main.mirror.pack())).toBe(false);
  });
});
