import { Raycaster, Vector3 } from 'three';
import { describe, expect, it } from 'vitest';
import { globalFromLimb, globalFromLimbQuaternion } from '../mocap/orientation';
import { chainPositions } from '../mocap/chain';
import { Playback } from './Playback';
import { Rig } from './Rig';
import { TwistHandle } from './TwistHandle';

describe('Playback', () => {
  it('finds the frame at a time on an uneven clock, playing, seeking back and looping', () => {
    const t = Float64Array.from({ length: 1000 }, (_, i) => 2 + i / 60 + 0.002 * Math.sin(i));
    const p = new Playback(t);
    const brute = () => {
      let k = 0;
      while (k + 1 < t.length && (t[k + 1] as number) <= p.start + p.time) k++;
      return k;
    };
    p.playing = true;
    for (let k = 0; k < 300; k++) {
      p.tick(1 / 60);
      expect(p.frame()).toBe(brute());
    }
    p.seek(3.3);
    expect(p.frame()).toBe(brute());
    p.seek(14);
    expect(p.frame()).toBe(brute());
    p.tick(100); // past the end: loops to the start
    expect(p.time).toBe(0);
    expect(p.frame()).toBe(0);
  });
});

describe('Rig', () => {
  it('places bones by the chain and turns them by quaternion and twist', () => {
    const spec = {
      names: ['torso', 'arm', 'forearm'],
      parents: [-1, 0, 1],
      lengthM: [0.5, 0.3, 0.27],
      offsetM: [0, 0, 0, 0, -0.18, 0, 0, 0, 0],
      rootM: [0, 0, 1],
    };
    const rig = new Rig(spec);
    const readings = [
      [-1, 0, 0],
      [0.3, 0.2, -0.9],
      [0.9, -0.1, 0.2],
    ] as const;
    const twist = [0.2, -1, 2.5];
    const quat = new Float32Array(12);
    const R = new Float64Array(27);
    readings.forEach(([x, y, z], b) => {
      globalFromLimbQuaternion(x, y, z, 0, quat, 4 * b);
      globalFromLimb(x, y, z, twist[b] as number, R, 9 * b);
    });
    rig.setPose(quat, 0, twist);
    const start = new Float64Array(9);
    const end = new Float64Array(9);
    chainPositions(R, spec, start, end);
    const v = new Vector3();
    for (let b = 0; b < 3; b++) {
      rig.jointPosition(b, v);
      expect(v.x).toBeCloseTo(start[3 * b] as number, 6);
      expect(v.y).toBeCloseTo(start[3 * b + 1] as number, 6);
      expect(v.z).toBeCloseTo(start[3 * b + 2] as number, 6);
      // the mesh's x axis is the bone direction, the first column of R
      const x = new Vector3(1, 0, 0).applyQuaternion(rig.bones[b]!.quaternion);
      expect(x.x).toBeCloseTo(R[9 * b] as number, 6);
      expect(x.z).toBeCloseTo(R[9 * b + 6] as number, 6);
    }
    rig.dispose();
  });
});

describe('TwistHandle: the whole ring grabs (issue 12, item 5)', () => {
  const hitAt = (x: number, y: number): boolean => {
    const h = new TwistHandle(0);
    h.update(new Vector3(0, 0, 1), 0); // knob at angle 0, on +x
    h.updateMatrixWorld(true);
    const ray = new Raycaster(new Vector3(x, y, 2), new Vector3(0, 0, -1));
    const hit = ray.intersectObjects(h.children, false)[0];
    const ok = hit?.object.userData.twistHandle === h;
    h.dispose();
    return ok;
  };

  it('a press anywhere on the ring, even opposite the knob and 2 cm off its line, grabs', () => {
    expect(hitAt(-0.11, 0)).toBe(true); // opposite the knob
    expect(hitAt(0, 0.13)).toBe(true); // 2 cm outside the drawn ring
    expect(hitAt(0, -0.09)).toBe(true); // 2 cm inside
  });

  it('a press in the ring’s middle or well outside it does not (it orbits the camera)', () => {
    expect(hitAt(0, 0)).toBe(false);
    expect(hitAt(0.2, 0.2)).toBe(false);
  });
});
