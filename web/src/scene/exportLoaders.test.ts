/**
 * Our exports through three.js's own importers (BVHLoader, GLTFLoader), as a web app or game
 * engine on three.js would load them: every bone of every frame points where our solve points
 * it (within 0.5°), heads within a millimetre, the frame count and rate exact, the humanoid
 * names. The files are fixtures/export (fixtures/make_export.py, checked current by
 * server/tests/export/test_loader_fixtures.py).
 */
import { readFileSync } from 'node:fs';
import { fileURLToPath } from 'node:url';
import {
  AnimationClip,
  AnimationMixer,
  Bone,
  LoopOnce,
  Object3D,
  Quaternion,
  Vector3,
} from 'three';
import { BVHLoader } from 'three/examples/jsm/loaders/BVHLoader.js';
import { GLTFLoader } from 'three/examples/jsm/loaders/GLTFLoader.js';
import { describe, expect, it } from 'vitest';

const DIR = fileURLToPath(new URL('../../../fixtures/export/', import.meta.url));

interface Poses {
  fps: number;
  frames: number;
  bones: string[];
  rest_dir: number[][];
  dir: number[][][];
  head_m: number[][][];
}

interface RetimedPoses extends Poses {
  clip_first_dir: number[][]; // the clip's own first pose, per bone: the span's first frame
  clip_last_dir: number[][]; // ... its last: the span's last frame
  span_s: [number];
}

const poses = JSON.parse(readFileSync(DIR + 'poses.json', 'utf8')) as Poses;
const retimed = JSON.parse(readFileSync(DIR + 'retimed_poses.json', 'utf8')) as RetimedPoses;
const _q = new Quaternion();
const _v = new Vector3();
const _p = new Vector3();

/** The worst angle, over bones, between two poses' bone directions, in °. */
function worstDeg(a: number[][], b: number[][]): number {
  return Math.max(
    ...a.map((u, i) => {
      const v = b[i] as number[];
      const cos =
        ((u[0] as number) * (v[0] as number) +
          (u[1] as number) * (v[1] as number) +
          (u[2] as number) * (v[2] as number)) /
        (Math.hypot(...u) * Math.hypot(...v));
      return (Math.acos(Math.min(1, Math.max(-1, cos))) * 180) / Math.PI;
    }),
  );
}

function check(
  root: Object3D,
  clip: AnimationClip,
  bones: Map<string, Object3D>,
  p: Poses = poses,
): void {
  const mixer = new AnimationMixer(root);
  const action = mixer.clipAction(clip);
  action.setLoop(LoopOnce, 1); // the last frame is at the clip's duration: no wrap to 0
  action.clampWhenFinished = true;
  action.play();
  let worstDeg = 0;
  let worstM = 0;
  for (let f = 0; f < p.frames; f++) {
    mixer.setTime(f / p.fps);
    root.updateMatrixWorld(true);
    p.bones.forEach((name, b) => {
      const bone = bones.get(name);
      if (!bone) throw new Error(`no bone ${name}`);
      const rest = p.rest_dir[b] as number[];
      bone.getWorldQuaternion(_q);
      _v.set(rest[0] as number, rest[1] as number, rest[2] as number).applyQuaternion(_q);
      const want = (p.dir[f] as number[][])[b] as number[];
      const cos = _v.dot(new Vector3(want[0], want[1], want[2])) / _v.length();
      worstDeg = Math.max(worstDeg, (Math.acos(Math.min(1, Math.max(-1, cos))) * 180) / Math.PI);
      bone.getWorldPosition(_p);
      const head = (p.head_m[f] as number[][])[b] as number[];
      worstM = Math.max(worstM, _p.distanceTo(new Vector3(head[0], head[1], head[2])));
    });
  }
  expect(worstDeg).toBeLessThan(0.5);
  expect(worstM).toBeLessThan(1e-3);
}

describe('three.js loads our exports with the same poses', () => {
  it('BVHLoader: the BVH', () => {
    const result = new BVHLoader().parse(readFileSync(DIR + 'take.bvh', 'utf8'));
    const bones = new Map<string, Object3D>(result.skeleton.bones.map((b: Bone) => [b.name, b]));
    // BVHLoader adds a bone per End Site, named ENDSITE
    const named = result.skeleton.bones.map((b: Bone) => b.name).filter((n) => n !== 'ENDSITE');
    expect(named).toEqual(poses.bones);
    const times = result.clip.tracks[0]?.times ?? new Float32Array(0);
    expect(times.length).toBe(poses.frames);
    // three.js keeps key times as float32
    expect((times[1] as number) - (times[0] as number)).toBeCloseTo(1 / poses.fps, 7);
    expect(times[poses.frames - 1]).toBeCloseTo((poses.frames - 1) / poses.fps, 5);
    const root = new Object3D();
    root.add(result.skeleton.bones[0] as Bone);
    check(root, result.clip, bones);
  });

  it('GLTFLoader: the GLB, with a skinned mesh', async () => {
    const data = readFileSync(DIR + 'take.glb');
    const buffer = data.buffer.slice(data.byteOffset, data.byteOffset + data.byteLength);
    const gltf = await new GLTFLoader().parseAsync(buffer, '');
    const bones = new Map<string, Object3D>();
    let skinned = 0;
    gltf.scene.traverse((o) => {
      if ((o as Bone).isBone) bones.set(o.name, o);
      if ((o as { isSkinnedMesh?: boolean }).isSkinnedMesh) skinned++;
    });
    expect([...bones.keys()].sort()).toEqual([...poses.bones].sort());
    expect(skinned).toBe(1);
    const clip = gltf.animations[0] as AnimationClip;
    expect(clip.tracks.every((t) => t.times.length === poses.frames)).toBe(true);
    expect(clip.duration).toBeCloseTo((poses.frames - 1) / poses.fps, 5);
    expect(
      (gltf.parser.json as { animations: { extras: { fps: number } }[] }).animations[0]?.extras.fps,
    ).toBe(poses.fps);
    check(gltf.scene, clip, bones);
  });
});

/** The three.js BVH and GLB of a file in fixtures/export: its root, clip and bones by name. */
function loadBvh(name: string) {
  const result = new BVHLoader().parse(readFileSync(DIR + name, 'utf8'));
  const bones = new Map<string, Object3D>(result.skeleton.bones.map((b: Bone) => [b.name, b]));
  const root = new Object3D();
  root.add(result.skeleton.bones[0] as Bone);
  return { root, clip: result.clip, bones };
}

async function loadGlb(name: string) {
  const data = readFileSync(DIR + name);
  const buffer = data.buffer.slice(data.byteOffset, data.byteOffset + data.byteLength);
  const gltf = await new GLTFLoader().parseAsync(buffer, '');
  const bones = new Map<string, Object3D>();
  gltf.scene.traverse((o) => {
    if ((o as Bone).isBone) bones.set(o.name, o);
  });
  return { root: gltf.scene, clip: gltf.animations[0] as AnimationClip, bones };
}

describe('three.js loads a retimed clip exported over a span of the take (issue 14)', () => {
  const n = Math.floor(retimed.span_s[0] * retimed.fps + 1e-6) + 1;

  for (const [format, load] of [
    ['BVHLoader: the BVH', () => Promise.resolve(loadBvh('retimed.bvh'))],
    ['GLTFLoader: the GLB', () => loadGlb('retimed.glb')],
  ] as const) {
    it(`${format}: the span's frames, the clip's first pose first and its last last`, async () => {
      const { root, clip, bones } = await load();
      expect(retimed.frames).toBe(n); // the span at 30 fps, not the take
      expect(clip.tracks.every((t) => t.times.length === n)).toBe(true);
      expect(clip.duration).toBeCloseTo((n - 1) / retimed.fps, 5);
      // the loader shows every frame's pose (check), and the span's first frame is the clip's
      // first pose, its last the clip's last, the frames between the clip retimed
      check(root, clip, bones, retimed);
      expect(worstDeg(retimed.dir[0] as number[][], retimed.clip_first_dir)).toBeLessThan(0.01);
      expect(worstDeg(retimed.dir[n - 1] as number[][], retimed.clip_last_dir)).toBeLessThan(0.01);
      expect(worstDeg(retimed.dir[n >> 1] as number[][], retimed.clip_first_dir)).toBeGreaterThan(
        5,
      );
    });
  }
});
