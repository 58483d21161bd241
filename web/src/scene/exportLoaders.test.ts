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

const poses = JSON.parse(readFileSync(DIR + 'poses.json', 'utf8')) as Poses;
const _q = new Quaternion();
const _v = new Vector3();
const _p = new Vector3();

function check(root: Object3D, clip: AnimationClip, bones: Map<string, Object3D>): void {
  const mixer = new AnimationMixer(root);
  const action = mixer.clipAction(clip);
  action.setLoop(LoopOnce, 1); // the last frame is at the clip's duration: no wrap to 0
  action.clampWhenFinished = true;
  action.play();
  let worstDeg = 0;
  let worstM = 0;
  for (let f = 0; f < poses.frames; f++) {
    mixer.setTime(f / poses.fps);
    root.updateMatrixWorld(true);
    poses.bones.forEach((name, b) => {
      const bone = bones.get(name);
      if (!bone) throw new Error(`no bone ${name}`);
      const rest = poses.rest_dir[b] as number[];
      bone.getWorldQuaternion(_q);
      _v.set(rest[0] as number, rest[1] as number, rest[2] as number).applyQuaternion(_q);
      const want = (poses.dir[f] as number[][])[b] as number[];
      const cos = _v.dot(new Vector3(want[0], want[1], want[2])) / _v.length();
      worstDeg = Math.max(worstDeg, (Math.acos(Math.min(1, Math.max(-1, cos))) * 180) / Math.PI);
      bone.getWorldPosition(_p);
      const head = (poses.head_m[f] as number[][])[b] as number[];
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
