import { Box3, Color, InstancedMesh, Matrix4, Mesh, MeshMatcapMaterial, Vector3 } from 'three';
import { describe, expect, it } from 'vitest';
import { chainPositions } from '../mocap/chain';
import { globalFromLimb, globalFromLimbQuaternion } from '../mocap/orientation';
import { emptyDocument, rigSpec, templateRig } from '../session/document';
import { Mannequin, SIDE_COLORS, sideOf } from './Mannequin';

// the demo's rig: torso up from the hips at 1 m, a right arm with hand, a lone left upper arm
const spec = {
  names: ['torso', 'right_upper_arm', 'right_forearm', 'right_hand', 'left_upper_arm'],
  parents: [-1, 0, 1, 2, 0],
  lengthM: [0.5, 0.3, 0.27, 0.18, 0.3],
  offsetM: [0, 0, 0, 0, -0.18, 0, 0, 0, 0, 0, 0, 0, 0, 0.18, 0],
  rootM: [0, 0, 1],
};
const READINGS = [
  [-1, 0, 0], // torso up
  [0.3, 0.2, -0.9],
  [0.9, -0.1, 0.2],
  [1, 0, 0],
  [1, 0, 0], // left arm down
] as const;

function posed(twist = [0.2, -1, 2.5, 0, 0.4], hasSensor?: boolean[]) {
  const m = new Mannequin(spec, hasSensor ? { hasSensor } : {});
  const quat = new Float32Array(4 * 5);
  const R = new Float64Array(45);
  READINGS.forEach(([x, y, z], b) => {
    globalFromLimbQuaternion(x, y, z, 0, quat, 4 * b);
    globalFromLimb(x, y, z, twist[b] as number, R, 9 * b);
  });
  m.setPose(quat, 0, twist);
  return { m, R };
}

function colorsOf(o: { traverse: Mesh['traverse'] }): Set<string> {
  const out = new Set<string>();
  o.traverse((c) => {
    if (c instanceof Mesh && c.material instanceof MeshMatcapMaterial)
      out.add(c.material.color.getHexString());
  });
  return out;
}

describe('Mannequin', () => {
  it('poses bones exactly as Rig does: joints by the chain, x along the bone', () => {
    const { m, R } = posed();
    const start = new Float64Array(15);
    const end = new Float64Array(15);
    chainPositions(R, spec, start, end);
    const v = new Vector3();
    for (let b = 0; b < 5; b++) {
      m.jointPosition(b, v);
      expect(v.x).toBeCloseTo(start[3 * b] as number, 6);
      expect(v.y).toBeCloseTo(start[3 * b + 1] as number, 6);
      expect(v.z).toBeCloseTo(start[3 * b + 2] as number, 6);
      const x = new Vector3(1, 0, 0).applyQuaternion(m.bones[b]!.quaternion);
      expect(x.x).toBeCloseTo(R[9 * b] as number, 6);
      expect(x.z).toBeCloseTo(R[9 * b + 6] as number, 6);
    }
    m.dispose();
  });

  it('reads as a person: head above the torso, legs to the floor, a shadow under it', () => {
    const { m } = posed([0, 0, 0, 0, 0]);
    m.updateMatrixWorld(true);
    const box = new Box3().setFromObject(m);
    expect(box.max.z).toBeGreaterThan(1.5 + 0.2); // torso ends at 1.5 m, the head above it
    expect(box.min.z).toBeLessThan(0.08); // legs and feet reach the floor
    const framed = m.box(new Box3());
    expect(framed.min.z).toBeLessThan(0.1);
    expect(framed.max.z).toBeGreaterThan(1.7);
    expect(m.shadow.position.z).toBeCloseTo(0.002, 6);
    expect(Math.hypot(m.shadow.position.x, m.shadow.position.y)).toBeLessThan(0.4);
    m.dispose();
  });

  it('tells left from right by colour and mutes bones without a sensor', () => {
    expect(sideOf('left_upper_arm')).toBe('left');
    expect(sideOf('upper_arm_l')).toBe('left');
    expect(sideOf('RightHand')).toBe('right');
    expect(sideOf('torso')).toBe('centre');
    const { m } = posed(undefined, [true, true, true, true, false]);
    const right = colorsOf(m.bones[1]!);
    const leftMuted = colorsOf(m.bones[4]!);
    expect(right.has(new Color(SIDE_COLORS.right).getHexString())).toBe(true);
    expect(leftMuted.has(new Color(SIDE_COLORS.left).getHexString())).toBe(false);
    expect(leftMuted.size).toBeGreaterThan(0);
    m.dispose();
  });

  it('tints only the limb whose reading is unreliable, and shows its gravity on demand', () => {
    const { m } = posed();
    const cols = Array.from({ length: 15 }, () => new Float32Array(1));
    const bones = [0, 1, 2, 3, 4].map((s) => ({
      sensor: s,
      R_limb_from_sensor: [1, 0, 0, 0, 1, 0, 0, 0, 1],
    }));
    READINGS.forEach(([x, y, z], s) => {
      const n = Math.hypot(x, y, z);
      cols[3 * s]![0] = x / n;
      cols[3 * s + 1]![0] = y / n;
      cols[3 * s + 2]![0] = z / n;
    });
    cols[3 * 2]![0] = 1.6; // the forearm swings hard: |a| = 1.6 g
    m.showSensors(true, true);
    m.setReadings(cols, 0, bones);
    expect(m.tintedBones()).toEqual([2]);
    const arrow = m.gravity[2]!;
    expect(arrow.visible).toBe(true);
    expect(arrow.scale.y).toBeGreaterThan(0.25 * 1.5); // longer than 1 g
    m.showSensors(false);
    expect(m.sensors.every((s) => !s || !s.visible)).toBe(true);
    m.dispose();
  });
});

describe('Mannequin without per-limb readings', () => {
  it('tints every limb on an unreliable frame and clears the tint on the next reliable one', () => {
    const m = new Mannequin(spec);
    const quat = new Float32Array(20);
    for (let b = 0; b < 5; b++) quat[4 * b + 3] = 1;
    m.setPose(quat, 0, [0, 0, 0, 0, 0], false);
    expect(m.tintedBones()).toEqual([0, 1, 2, 3, 4]);
    m.setPose(quat, 0, [0, 0, 0, 0, 0], true);
    expect(m.tintedBones()).toEqual([]);
    m.dispose();
  });

  it('stands a legs rig on the ground when the session says so, as Rig does', () => {
    // legs hanging straight down from a pelvis at 1 m: 0.88 m of leg, so 12 cm in the air
    const doc = { ...emptyDocument(), rig: templateRig('legs') };
    const quat = new Float32Array(4 * 5);
    ['pelvis', 'right_thigh', 'right_shin', 'left_thigh', 'left_shin'].forEach((name, b) =>
      globalFromLimbQuaternion(name === 'pelvis' ? -1 : 1, 0, 0, 0, quat, 4 * b),
    );
    const lowest = (m: Mannequin) =>
      Math.min(
        ...Array.from(m.end).filter((_, i) => i % 3 === 2),
        ...Array.from(m.start).filter((_, i) => i % 3 === 2),
      );
    const off = new Mannequin({ ...rigSpec(doc), ground: false });
    off.setPose(quat, 0, [0, 0, 0, 0, 0]);
    expect(lowest(off)).toBeGreaterThan(0.05);
    const on = new Mannequin(rigSpec(doc)); // ground contact: on by default with legs
    on.setPose(quat, 0, [0, 0, 0, 0, 0]);
    expect(lowest(on)).toBeCloseTo(0, 6);
    expect(on.start[2]).toBeCloseTo((off.start[2] as number) - lowest(off), 6);
    off.dispose();
    on.dispose();
  });
});

describe('Mannequin, drawn cheaply', () => {
  it('merges each bone’s fixed pieces and the joints: 10 draw calls for the demo rig, were 29', () => {
    const m = new Mannequin(spec);
    let meshes = 0;
    m.traverseVisible((o) => {
      if (o instanceof Mesh) meshes++;
    });
    // 5 bones + the left arm's rest-pose forearm and hand + the joints + 2 legs + the shadow
    expect(meshes).toBe(10);
    m.dispose();
  });

  it('draws no ball hidden in the next joint’s ball, and no disc inside a ball', () => {
    // the test rig: an arm with its hand, whose upper arm's and forearm's end balls lie inside
    // the forearm's and hand's joint balls; the rest-pose forearm and the shins end in balls
    const m = new Mannequin(spec);
    let triangles = 0;
    m.traverseVisible((o) => {
      if (!(o instanceof Mesh)) return;
      const g = o.geometry;
      const n = (g.index ? g.index.count : g.getAttribute('position').count) / 3;
      triangles += o instanceof InstancedMesh ? n * o.count : n;
    });
    expect(triangles).toBe(3352 - 2 * 120 - 3 * 24); // 2 balls (10 × 7) and 3 cylinders' discs
    m.dispose();
  });

  it('draws each joint’s ball at its joint, posed', () => {
    const { m } = posed();
    let balls: InstancedMesh | null = null;
    m.traverse((o) => {
      if (o instanceof InstancedMesh) balls = o;
    });
    const at = new Vector3();
    const joint = new Vector3();
    const matrix = new Matrix4();
    for (let b = 0; b < 5; b++) {
      (balls as unknown as InstancedMesh).getMatrixAt(b, matrix);
      at.setFromMatrixPosition(matrix);
      m.jointPosition(b, joint);
      expect(at.distanceTo(joint)).toBeLessThan(1e-6);
    }
    m.dispose();
  });
});
