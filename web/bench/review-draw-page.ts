/**
 * In-page part of review-draw.ts: what the review page's WebGL draw costs, part by part. Each
 * configuration builds its own renderer and scene in the 1180×650 viewport, renders animation
 * frames (the figure posed anew each frame, as playing does) and reports the interval between
 * frames and the JS time in render(). `viewport` runs the shipped Viewport instead (600 frames,
 * the last 200 counted: after the adaptive resolution settled). Results on window.__bench.
 */
import {
  AmbientLight,
  CircleGeometry,
  Color,
  DirectionalLight,
  GridHelper,
  HemisphereLight,
  Mesh,
  MeshBasicMaterial,
  MeshLambertMaterial,
  MeshMatcapMaterial,
  MeshPhongMaterial,
  MeshStandardMaterial,
  PerspectiveCamera,
  Scene,
  WebGLRenderer,
} from 'three';
import { Mannequin } from '../src/scene/Mannequin';
import { Viewport } from '../src/scene/Viewport';
import { median } from './solve-core';
import { animationFrames } from './animationFrames';

declare global {
  interface Window {
    __bench?: { lines: string[]; done: boolean; error?: string };
    __configs?: Config[];
    /** render.worker.ts bundled (review-draw.ts), for `worker` configurations. */
    __workerSource?: string;
  }
}

export interface Config {
  label: string;
  antialias?: boolean;
  pixelRatio?: number;
  floor?: boolean;
  /** The floor disc's material (with `floor`). */
  floorMaterial?: 'standard' | 'basic';
  grid?: boolean;
  /** The four lights of Viewport (hemisphere, ambient, two directional). */
  lights?: boolean;
  figures?: number;
  clearOnly?: boolean;
  /** The figure's material: its own matcap (the default) or this kind, same colour. */
  material?: 'matcap' | 'standard' | 'lambert' | 'phong' | 'basic';
  /** The shipped view instead: Viewport with a Mannequin, drawn by viewport.render(). */
  viewport?: boolean;
  /** With `viewport`: the adaptive resolution on (the default) or off. */
  adaptive?: boolean;
  /** With `viewport`: drawn in the render worker (its own frame intervals are reported too). */
  worker?: boolean;
  /** With `worker`: the worker's work emulated this many times slower (CDP does not reach it). */
  workerThrottle?: number;
}

const SPEC = {
  names: ['torso', 'right_upper_arm', 'right_forearm', 'right_hand', 'left_upper_arm'],
  parents: [-1, 0, 1, 2, 0],
  lengthM: [0.5, 0.3, 0.27, 0.18, 0.3],
  offsetM: [0, 0, 0, 0, -0.18, 0, 0, 0, 0, 0, 0, 0, 0, 0.18, 0],
  rootM: [0, 0, 1],
};

function p95(xs: number[]): number {
  const s = [...xs].sort((a, b) => a - b);
  return s[Math.floor(0.95 * s.length)] as number;
}

async function runViewport(c: Config): Promise<string> {
  const host = document.getElementById('v') as HTMLDivElement;
  const source = window.__workerSource ?? '';
  const viewport = new Viewport(host, false, {
    worker: c.worker ?? false,
    spawnWorker: () => new Worker(URL.createObjectURL(new Blob([source]))),
  });
  // (the main thread draws the first frames until the worker has drawn one)
  if (c.worker && viewport.fallback) throw new Error(`no worker: ${viewport.fallback}`);
  viewport.adaptive = c.adaptive ?? true;
  viewport.setWorkerThrottle(c.workerThrottle ?? 1);
  if (c.grid === false) (viewport.scene.children[0] as GridHelper).visible = false; // added first
  const m = new Mannequin(SPEC);
  viewport.setRig(m);
  const B = SPEC.names.length;
  const quat = new Float32Array(4 * B);
  for (let b = 0; b < B; b++) quat[4 * b + 3] = 1;
  const twist = new Float64Array(B);
  const N = 600;
  const { intervals, work } = await animationFrames(N, (k) => {
    twist[1] = k * 0.05;
    m.setPose(quat, 0, twist);
    viewport.render();
  });
  if (c.worker && viewport.where !== 'worker') throw new Error('the worker never drew a frame');
  const worker = await viewport.workerStats();
  const info = viewport.drawInfo;
  const iv = intervals.slice(N - 200);
  const wv = worker ? worker.intervalMs.slice(-200) : [];
  const drawnIn = worker
    ? `; the worker's frames: ${median(wv).toFixed(1)} ms, p95 ${p95(wv).toFixed(1)} ms, ` +
      `work ${median(worker.workMs.slice(-200)).toFixed(2)} ms`
    : '';
  const line =
    `| ${c.label} (${viewport.multisampled ? 'multisampled' : 'no multisampling'}, pixel ratio ` +
    `at the end ${viewport.resolution.ratio.toFixed(2)}) | ${info.calls} | ${info.triangles} | ` +
    `${median(iv).toFixed(1)} ms (${(1000 / median(iv)).toFixed(0)} fps); p95 ${p95(iv).toFixed(1)} ms${drawnIn} | ` +
    `${median(work).toFixed(2)} ms |`;
  viewport.renderer?.forceContextLoss();
  viewport.dispose();
  await new Promise((r) => setTimeout(r, 400));
  return line;
}

async function run(c: Config): Promise<string> {
  if (c.viewport) return runViewport(c);
  const host = document.getElementById('v') as HTMLDivElement;
  const renderer = new WebGLRenderer({ antialias: c.antialias ?? true });
  renderer.setPixelRatio(c.pixelRatio ?? 1);
  renderer.setSize(host.clientWidth, host.clientHeight);
  host.appendChild(renderer.domElement);
  const scene = new Scene();
  scene.background = new Color(0x20252e);
  const camera = new PerspectiveCamera(40, host.clientWidth / host.clientHeight, 0.05, 100);
  camera.up.set(0, 0, 1);
  camera.position.set(2.2, -2.6, 1.7);
  camera.lookAt(0, 0, 1);
  if (c.grid) {
    const g = new GridHelper(4, 16, 0x556070, 0x30363f);
    g.rotation.x = Math.PI / 2;
    scene.add(g);
  }
  if (c.floor)
    scene.add(
      new Mesh(
        new CircleGeometry(2.2, 64),
        c.floorMaterial === 'basic'
          ? new MeshBasicMaterial({ color: 0x2c323d })
          : new MeshStandardMaterial({ color: 0x2c323d, roughness: 0.95 }),
      ),
    );
  if (c.lights) {
    scene.add(new HemisphereLight(0xdfe8ff, 0x3a3228, 1.1));
    scene.add(new AmbientLight(0xffffff, 0.25));
    const sun = new DirectionalLight(0xffffff, 1.9);
    sun.position.set(2.5, -2, 4);
    scene.add(sun);
    const rim = new DirectionalLight(0x9fb4ff, 0.6);
    rim.position.set(-3, 2.5, 2);
    scene.add(rim);
  }
  const figures: Mannequin[] = [];
  const B = SPEC.names.length;
  const quat = new Float32Array(4 * B);
  for (let b = 0; b < B; b++) quat[4 * b + 3] = 1;
  const twist = new Float64Array(B);
  for (let k = 0; k < (c.figures ?? 0); k++) {
    const m = new Mannequin(SPEC);
    m.position.x = k * 0.8;
    scene.add(m);
    figures.push(m);
  }
  const kind = c.material ?? 'matcap';
  if (kind !== 'matcap')
    scene.traverse((o) => {
      if (!(o instanceof Mesh) || !(o.material instanceof MeshMatcapMaterial)) return;
      const color = o.material.color;
      const vertexColors = o.material.vertexColors; // the figure's body: its tones per vertex
      o.material =
        kind === 'standard'
          ? new MeshStandardMaterial({ color, vertexColors, roughness: 0.55, metalness: 0.05 })
          : kind === 'lambert'
            ? new MeshLambertMaterial({ color, vertexColors })
            : kind === 'phong'
              ? new MeshPhongMaterial({ color, vertexColors })
              : new MeshBasicMaterial({ color, vertexColors });
    });
  const { intervals, work } = await animationFrames(240, (k) => {
    twist[1] = k * 0.05;
    for (const m of figures) m.setPose(quat, 0, twist);
    if (c.clearOnly) renderer.clear();
    else renderer.render(scene, camera);
  });
  const info = renderer.info.render;
  const iv = intervals.slice(20); // after the shaders are compiled
  const line = `| ${c.label} | ${info.calls} | ${info.triangles} | ${median(iv).toFixed(1)} ms (${(1000 / median(iv)).toFixed(0)} fps); p95 ${p95(iv).toFixed(1)} ms | ${median(work).toFixed(2)} ms |`;
  for (const m of figures) m.dispose();
  renderer.dispose();
  renderer.forceContextLoss();
  renderer.domElement.remove();
  await new Promise((r) => setTimeout(r, 200));
  return line;
}

async function main(): Promise<void> {
  const out: string[] = [];
  window.__bench = { lines: out, done: false };
  await new Promise((r) => setTimeout(r, 200));
  for (const c of window.__configs ?? []) out.push(await run(c));
  window.__bench.done = true;
}

main().catch((e: unknown) => {
  window.__bench = { lines: [], done: true, error: String(e) };
});
