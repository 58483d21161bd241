/// <reference lib="webworker" />
/**
 * The render worker (see renderWorker.ts for the messages): the review page's WebGL draw off the
 * main thread. With software compositing the browser reads the canvas back at each commit
 * (GLES2::ReadPixels) and the committing thread waits for the rasteriser: here that thread is
 * this worker, so the main thread's timeline, controls and comments keep their frame rate.
 */
import { PerspectiveCamera, Scene, WebGLRenderer } from 'three';
import { AdaptiveResolution } from './AdaptiveResolution';
import { Mannequin } from './Mannequin';
import type { FromWorker, InitMessage, ToWorker, WorkerStats } from './renderWorker';
import { SceneMirror } from './SceneMirror';
import { buildStage, isSoftware, rendererName } from './stage';

declare const self: DedicatedWorkerGlobalScope;

const MAX_SAMPLES = 4096;

interface State {
  renderer: WebGLRenderer;
  scene: Scene;
  figure: Mannequin | null;
  camera: PerspectiveCamera;
  mirror: SceneMirror;
  resolution: AdaptiveResolution;
  adaptive: boolean;
  throttle: number;
  width: number;
  height: number;
  name: string;
  multisampled: boolean;
}

let state: State | null = null;
/** false: each frame only clears the canvas (Viewport.setWorkerDrawsScene). */
let drawsScene = true;
let pending: Float32Array | null = null;
let pendingSeq = 0;
let scheduled = false;
/** A longer gap between two drawn frames is a pause (nothing changed), not the draw's time. */
const PAUSE_MS = 500;
let lastDrawMs = 0;
let drawn = 0;
let replaced = 0;
/** Animation frames that came with no packet waiting (within IDLE_TICKS of the last). */
let empty = 0;
let lastDrawnNote = 0;
let intervals: number[] = [];
let work: number[] = [];

function post(m: FromWorker): void {
  self.postMessage(m);
}

// a worker's animation frames where the browser has them (Chrome, Firefox), else as soon as may be
const paceByRaf = typeof self.requestAnimationFrame === 'function';
const nextFrame = (cb: (t: number) => void): void => {
  if (paceByRaf) self.requestAnimationFrame(cb);
  else setTimeout(() => cb(performance.now()), 0);
};

// asked as the script loads (started ahead of need, renderWorkerPool.ts): the first WebGL
// context of a worker costs the GPU process's set-up, which is then done before the first pose
const name = rendererName(new OffscreenCanvas(1, 1));

function init(m: InitMessage): void {
  const software = isSoftware(name);
  const renderer = new WebGLRenderer({
    canvas: m.canvas,
    antialias: m.dpr < 2 && !software,
    preserveDrawingBuffer: false,
  });
  const scene = new Scene();
  buildStage(scene);
  const camera = new PerspectiveCamera(40, 1, 0.05, 100);
  const resolution = new AdaptiveResolution({ maxRatio: m.dpr });
  renderer.setPixelRatio(m.dpr);
  renderer.setSize(m.width, m.height, false);
  const multisampled = renderer.getContextAttributes()?.antialias ?? false;
  state = {
    renderer,
    scene,
    figure: null,
    camera,
    mirror: new SceneMirror(scene, camera),
    resolution,
    adaptive: m.adaptive,
    throttle: m.throttle,
    width: m.width,
    height: m.height,
    name,
    multisampled,
  };
  post({ type: 'ready', multisampled, renderer: name });
}

/** The last frame's own work (apply + render), ms: what an emulated slower CPU stretches. */
let lastSpentMs = 0;
const MAX_STRETCHED_MS = 1000 / 60;
/** Animation frames without a packet in a row; after IDLE_TICKS the worker stops ticking. */
let idleTicks = 0;
const IDLE_TICKS = 30;

function draw(nowMs: number): void {
  scheduled = false;
  const s = state;
  if (!s) return;
  if (!pending) {
    // nothing new on this frame: keep ticking a while (a packet that comes later in the frame
    // is drawn on the next one; stopping and asking again for an animation frame when it came
    // made the worker draw every other frame), then rest until the next packet
    empty++;
    if (++idleTicks < IDLE_TICKS) {
      scheduled = true;
      nextFrame(draw);
    }
    return;
  }
  idleTicks = 0;
  // a CPU `throttle` times slower would take (throttle − 1) times the work longer before the
  // frame is done: spend that long first, inside this animation frame, so the frame is handed on
  // when a slower CPU would hand it on. It busy-waits as the DevTools throttle itself does
  // (Blink's ThreadCPUThrottler spins in the throttled thread's signal handler): waiting in a
  // timer instead moved the draw out of the animation frame, and the worker then drew every
  // other refresh even when the emulated work fitted in one (33 ms against 16.7 ms median).
  // (at most a frame's work is stretched: a longer frame is the GPU process's wait, which a slower
  // CPU would not make longer, and stretching it starved the next frames)
  const delay = s.throttle > 1 ? (s.throttle - 1) * Math.min(lastSpentMs, MAX_STRETCHED_MS) : 0;
  const from = performance.now();
  if (delay >= 0.5) while (performance.now() - from < delay);
  drawNow(nowMs, delay >= 0.5 ? performance.now() - from : 0);
}

function drawNow(nowMs: number, delayMs: number): void {
  const s = state;
  const packet = pending;
  const seq = pendingSeq;
  pending = null;
  if (!s || !packet) {
    scheduled = false;
    return;
  }
  const begin = performance.now();
  // the interval between two drawn frames, while frames keep coming, is what the user sees
  if (drawn > 0 && nowMs - lastDrawMs < PAUSE_MS) {
    const dt = nowMs - lastDrawMs;
    if (intervals.length < MAX_SAMPLES) intervals.push(dt);
    if (s.adaptive && s.resolution.frame(dt)) {
      s.renderer.setPixelRatio(s.resolution.ratio);
      post({ type: 'resolution', ratio: s.resolution.ratio, changes: s.resolution.changes });
    }
  }
  if (s.mirror.apply(packet)) {
    if (drawsScene) s.renderer.render(s.scene, s.camera);
    else s.renderer.clear();
  }
  drawn++;
  lastDrawMs = nowMs;
  lastSpentMs = performance.now() - begin;
  if (work.length < MAX_SAMPLES) work.push(lastSpentMs + delayMs);
  // tick on: a packet that comes meanwhile is drawn on the next animation frame
  scheduled = true;
  nextFrame(draw);
  // the first frames at once (the page marks its first pose when one is on screen), then now
  // and then
  if (drawn <= 10 || nowMs - lastDrawnNote > 250) {
    lastDrawnNote = nowMs;
    const r = s.renderer.info.render;
    post({ type: 'drawn', drawn, seq, calls: r.calls, triangles: r.triangles });
  }
}

self.onmessage = (e: MessageEvent<ToWorker>) => {
  const m = e.data;
  try {
    if (m.type === 'init') init(m);
    else if (m.type === 'figure' && state) {
      // the same figure as the main thread's, built from the same spec (SceneMirror)
      state.figure?.dispose();
      state.figure = new Mannequin(m.spec, { hasSensor: m.hasSensor });
      state.scene.add(state.figure);
      state.mirror.refresh();
    } else if (m.type === 'size' && state) {
      state.width = m.width;
      state.height = m.height;
      state.renderer.setSize(m.width, m.height, false);
    } else if (m.type === 'frame') {
      if (pending) replaced++;
      pending = m.packet;
      pendingSeq = m.seq;
      if (!scheduled) {
        scheduled = true;
        nextFrame(draw);
      }
    } else if (m.type === 'adaptive' && state) {
      state.adaptive = m.on;
    } else if (m.type === 'throttle' && state) {
      state.throttle = m.rate;
    } else if (m.type === 'drawScene') {
      drawsScene = m.on;
    } else if (m.type === 'stats') {
      const s = state;
      const r = s?.renderer.info.render;
      const stats: WorkerStats = {
        drawn,
        replaced,
        empty,
        ratio: s?.resolution.ratio ?? 0,
        changes: s?.resolution.changes ?? 0,
        calls: r?.calls ?? 0,
        triangles: r?.triangles ?? 0,
        multisampled: s?.multisampled ?? false,
        renderer: s?.name ?? '',
        intervalMs: intervals,
        workMs: work,
      };
      post({ type: 'stats', id: m.id, stats });
      if (m.reset) {
        intervals = [];
        work = [];
      }
    }
  } catch (err) {
    post({ type: 'failed', message: err instanceof Error ? err.message : String(err) });
  }
};
