import { Box3, Color, Float32BufferAttribute, Mesh, Vector3, type Object3D } from 'three';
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

function colorsOf(m: Mannequin, b: number): Set<string> {
  return new Set(m.drawnColors(b).map((c) => c.getHexString()));
}

/** The figure's vertices as drawn now (the body posed as before a draw), world frame. */
function drawnBox(m: Mannequin): Box3 {
  m.updateMatrixWorld(true);
  m.poseBody();
  const box = new Box3().setFromBufferAttribute(
    m.body.geometry.getAttribute('position') as Float32BufferAttribute,
  );
  return box.applyMatrix4(m.body.matrixWorld);
}

/** The drawn colour of each of the body's vertices that part `o` moves. */
function vertexColors(m: Mannequin, o: Object3D): string[] {
  m.updateMatrixWorld(true);
  m.poseBody();
  return m.drawnVertices(o).map((v) => v.color.getHexString());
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
    const box = drawnBox(m);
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
    const right = colorsOf(m, 1);
    const leftMuted = colorsOf(m, 4);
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
    // drawn in the tint: the (orange) forearm's vertices go red, the upper arm's stay orange
    const orange = new Color(SIDE_COLORS.right).getHexString();
    expect(new Set(vertexColors(m, m.bones[1]!))).toEqual(new Set([orange]));
    const forearm = new Set(vertexColors(m, m.bones[2]!));
    expect(forearm.size).toBe(1);
    expect(forearm.has(orange)).toBe(false);
    expect(new Color(`#${[...forearm][0]}`).g).toBeLessThan(0.4);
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
  it('draws the whole figure in one call and its shadow in another: 2, were 10 (29 before)', () => {
    const m = new Mannequin(spec);
    let meshes = 0;
    m.traverseVisible((o) => {
      if (o instanceof Mesh) meshes++;
    });
    expect(meshes).toBe(2);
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
      triangles += (g.index ? g.index.count : g.getAttribute('position').count) / 3;
    });
    expect(triangles).toBe(3352 - 2 * 120 - 3 * 24); // 2 balls (10 × 7) and 3 cylinders' discs
    m.dispose();
  });

  it('draws each joint’s ball at its joint and each bone’s pieces along it, posed', () => {
    const { m, R } = posed();
    m.updateMatrixWorld(true);
    m.poseBody();
    const joint = new Vector3();
    for (let b = 0; b < 5; b++) {
      const ball = m.drawnVertices(m.joints[b]!).map((v) => v.at);
      expect(ball.length).toBeGreaterThan(50);
      m.jointPosition(b, joint);
      expect(
        new Box3().setFromPoints(ball).getCenter(new Vector3()).distanceTo(joint),
      ).toBeLessThan(1e-5);
      // the bone's own pieces run along its x (R's first column) from the joint, its length
      const along = new Vector3(R[9 * b]!, R[9 * b + 3]!, R[9 * b + 6]!);
      const t = m.drawnVertices(m.bones[b]!).map((v) => v.at.sub(joint).dot(along));
      expect(t.length).toBeGreaterThan(50);
      expect(Math.min(...t)).toBeGreaterThan(-0.15);
      expect(Math.max(...t)).toBeGreaterThan(0.8 * spec.lengthM[b]!);
    }
    // moved again when the pose changes
    const before = m.drawnVertices(m.bones[1]!)[0]!.at;
    const quat = new Float32Array(20);
    for (let k = 0; k < 5; k++) quat[4 * k + 3] = 1;
    m.setPose(quat, 0, [0, 0, 0, 0, 0]);
    m.updateMatrixWorld(true);
    m.poseBody();
    expect(m.drawnVertices(m.bones[1]!)[0]!.at.distanceTo(before)).toBeGreaterThan(0.05);
    m.dispose();
  });
});
