/**
 * The 3D view: renderer, a z-up camera with OrbitControls (mouse and touch), a floor grid,
 * lights, the rig and its twist handles. Picking a handle takes the pointer from the orbit
 * controls; dragging turns the joint about the vertical and reports the new twist.
 *
 * What the draw costs (issue 15, bench/review-draw.ts). A trace of last round's draw under a 4x
 * CPU throttle showed the main thread waiting in GLES2::ReadPixels at each commit (software
 * compositing reads the canvas back) while the GPU process's SwiftShader drew: the throttle
 * stretches that wait too, so the rasteriser's time is what to cut. A software rasteriser or a
 * tablet's GPU spends the frame on pixels, so the floor is the grid alone (a floor disc under
 * the figure, even unlit, took the view from 17 to 50 ms between frames under a 4x CPU
 * throttle; a lit one alone 67 ms), the figure is drawn cheaply (Mannequin.ts), the pixel ratio
 * adapts to the frame rate (AdaptiveResolution: `resolution` says where it is) and, with
 * `drawOnChange`, a frame is drawn only when the camera, the figure's pose, its look
 * (`Mannequin.appearance`) or the size changed, or `invalidate()` was called.
 *
 * With `{ worker: true }` (the review page) the draw itself leaves the main thread: the canvas
 * is handed to render.worker.ts (transferControlToOffscreen), which builds the same stage and
 * figure and draws each frame the main thread packs (SceneMirror) on its own animation frame,
 * adapting the pixel ratio to its own frames. The main thread keeps the scene, the pose, the
 * camera, the follow, the orbit/pinch controls and picking, and no longer waits for the
 * rasteriser's read-back. Until the worker has drawn its first frame (its script, context and
 * shaders take a moment) the main thread draws on a canvas over the worker's, then hands over,
 * so the first view does not wait for the worker. Where the browser cannot draw WebGL in a
 * worker, or the worker fails, the view is drawn here as before (`where` says which, `fallback`
 * why).
 */
import {
  Box3,
  PerspectiveCamera,
  Plane,
  Raycaster,
  Scene,
  Vector2,
  Vector3,
  WebGLRenderer,
  type GridHelper,
  type Object3D,
} from 'three';
import { OrbitControls } from 'three/examples/jsm/controls/OrbitControls.js';
import { AdaptiveResolution } from './AdaptiveResolution';
import { frameBox, followBox, type ViewName } from './CameraFraming';
import { Mannequin } from './Mannequin';
import type { FromWorker, ToWorker, WorkerStats } from './renderWorker';
import type { Rig } from './Rig';
import { canDrawInWorker, takeRenderWorker } from './renderWorkerPool';
import { SceneMirror } from './SceneMirror';
import { buildStage, isSoftware, rendererName } from './stage';
import { TwistHandle } from './TwistHandle';

const _ndc = new Vector2();
const _hit = new Vector3();
const _v = new Vector3();
const _plane = new Plane();
const _up = new Vector3(0, 0, 1);
const _box = new Box3();
/** Draw a still view again at least this often (ms), whatever drawOnChange says. */
const IDLE_REDRAW_MS = 1000;

let software: boolean | null = null;

export { canDrawInWorker } from './renderWorkerPool';

/** Whether WebGL is drawn by a software rasteriser here (asked once, of a throwaway context). */
export function softwareRasteriser(): boolean {
  if (software !== null) return software;
  software = isSoftware(rendererName(document.createElement('canvas')));
  return software;
}

export interface ViewportOptions {
  /**
   * Draw in a worker through an OffscreenCanvas when the browser can (a Mannequin figure only;
   * the main thread keeps the scene, the camera and the controls and posts each frame to it).
   */
  worker?: boolean;
  /** How to start the render worker (a benchmark's bundle; default: render.worker.ts). */
  spawnWorker?: () => Worker;
}

/** What the viewport draws: the stick rig or the mannequin (same pose API). */
export type Figure = Rig | Mannequin;

export interface TwistDrag {
  bone: number;
  startAngleRad: number;
  startTwistRad: number;
}

export class Viewport {
  /** The main thread's renderer; null while the view is drawn in the worker. */
  renderer: WebGLRenderer | null = null;
  /** The view's canvas (drawn by the main thread's renderer or by the worker). */
  canvas: HTMLCanvasElement;
  /** Where the view is drawn: in a worker (OffscreenCanvas) or on the main thread. */
  where: 'worker' | 'main' = 'main';
  /** Why the view is drawn on the main thread though a worker was asked for (or null). */
  fallback: string | null = null;
  readonly scene = new Scene();
  readonly camera = new PerspectiveCamera(40, 1, 0.05, 100);
  readonly controls: OrbitControls;
  readonly handles: TwistHandle[] = [];
  private readonly grid: GridHelper;
  private readonly raycaster = new Raycaster();
  private rig: Figure | null = null;
  /** Keep the figure in view as it moves (the user's orbit is kept). */
  follow = true;
  private lastRender = 0;
  /** Draw only when something changed (the review page); false: every render() draws. */
  drawOnChange = false;
  private adaptiveOn = true;
  /**
   * The pixel ratio the view draws at, adapted to the frame rate (in the worker, to the
   * worker's frames; its ratio and changes are mirrored here).
   */
  readonly resolution: AdaptiveResolution;
  /** Whether the renderer multisamples (not at 2 device pixels per CSS pixel, nor in software). */
  multisampled = false;
  /**
   * Frames drawn (in the worker: posted to it) and frames skipped as unchanged (for the tests);
   * `worker` is what the worker says it drew.
   */
  readonly draws = { drawn: 0, skipped: 0, worker: 0 };
  /**
   * Called when a frame is on the canvas, with the number of frames drawn (`draws.drawn`) up to
   * and including it: at once on the main thread, when the worker says so in a worker.
   */
  onPresented: ((drawn: number) => void) | null = null;
  /** The last drawn frame's draw calls and triangles. */
  readonly drawInfo = { calls: 0, triangles: 0 };
  private worker: Worker | null = null;
  /** The canvas the worker draws on (transferred), while there is a worker. */
  private workerCanvas: HTMLCanvasElement | null = null;
  /** The main thread draws until the worker has drawn a frame, then hands the view over. */
  private handingOver = false;
  private workerRatio = 0;
  private mirror: SceneMirror | null = null;
  private packet: Float32Array = new Float32Array(0);
  private statsWaiting = new Map<number, (s: WorkerStats | null) => void>();
  private statsId = 0;
  private readonly dpr: number;
  private dirty = true;
  private lastDrawMs = 0;
  private drewLast = false;
  private readonly drawnCamera = new Float64Array(17);
  private drawnPose = new Float64Array(0);
  private drawnAppearance = -1;
  private drag: TwistDrag | null = null;
  private readonly resizeObserver: ResizeObserver;
  /** Called when the adaptive resolution changes the pixel ratio. */
  onResolution: ((ratio: number) => void) | null = null;
  /** Called while a handle is dragged: the joint's new twist. */
  onTwist: ((bone: number, twistRad: number) => void) | null = null;
  /** The twist of a joint now (for starting a drag). */
  twistOf: (bone: number) => number = () => 0;

  private readonly onPointerDown = (e: PointerEvent) => this.pointerDown(e);
  private readonly onPointerMove = (e: PointerEvent) => this.pointerMove(e);
  private readonly onPointerUp = (e: PointerEvent) => this.pointerUp(e);

  constructor(
    readonly container: HTMLElement,
    readonly editable: boolean,
    options: ViewportOptions = {},
  ) {
    // at two device pixels per CSS pixel (a tablet) edges are fine without multisampling,
    // which costs a software or mobile rasteriser the most; the ratio is capped at 2. A software
    // rasteriser (SwiftShader, llvmpipe: what a browser falls back to on a blocklisted GPU) gets
    // none either: with it the figure took 50 ms between frames under a 4x CPU throttle, 17 ms
    // without it (bench/review-draw.ts)
    const dpr = Math.min(window.devicePixelRatio || 1, 2);
    this.dpr = dpr;
    this.resolution = new AdaptiveResolution({ maxRatio: dpr });
    if (options.worker && canDrawInWorker()) {
      // the worker's canvas, under the main thread's until the worker has drawn its first frame:
      // its script, context and shaders take a moment, and the first view does not wait for them
      const canvas = document.createElement('canvas');
      canvas.classList.add('viewport__canvas');
      container.appendChild(canvas);
      this.workerCanvas = canvas;
      this.startWorker(canvas, options.spawnWorker);
      this.canvas = this.mainRenderer().domElement;
      this.canvas.style.position = 'absolute';
      this.canvas.style.left = '0';
      this.canvas.style.top = '0';
    } else {
      if (options.worker) this.fallback = 'this browser cannot draw WebGL in a worker';
      this.canvas = this.mainRenderer().domElement;
    }
    this.canvas.classList.add('viewport__canvas');
    container.appendChild(this.canvas);
    this.camera.up.set(0, 0, 1); // the method's global frame: z up
    this.camera.position.set(2.2, -2.6, 1.7);
    this.controls = new OrbitControls(this.camera, this.canvas);
    this.controls.target.set(0, 0, 1.1);
    this.controls.enableDamping = true;
    this.controls.update();
    this.grid = buildStage(this.scene);
    this.listen(this.canvas);
    this.resizeObserver = new ResizeObserver(() => this.resize());
    this.resizeObserver.observe(container);
    this.resize();
  }

  /** Adapt the pixel ratio to the frame rate (on unless a test needs fixed pixels). */
  get adaptive(): boolean {
    return this.adaptiveOn;
  }

  set adaptive(on: boolean) {
    this.adaptiveOn = on;
    this.post({ type: 'adaptive', on });
  }

  private mainRenderer(): WebGLRenderer {
    const renderer = new WebGLRenderer({
      antialias: this.dpr < 2 && !softwareRasteriser(),
      preserveDrawingBuffer: false,
    });
    this.multisampled = renderer.getContextAttributes()?.antialias ?? false;
    renderer.setPixelRatio(this.resolution.ratio);
    this.renderer = renderer;
    this.where = 'main';
    return renderer;
  }

  private startWorker(canvas: HTMLCanvasElement, spawn?: () => Worker): void {
    const offscreen = canvas.transferControlToOffscreen();
    const worker = spawn?.() ?? takeRenderWorker();
    this.worker = worker;
    this.handingOver = true;
    this.mirror = new SceneMirror(this.scene, this.camera);
    worker.onmessage = (e: MessageEvent<FromWorker>) => this.fromWorker(e.data);
    worker.onerror = (e: ErrorEvent) => {
      e.preventDefault();
      this.fallBack(`the render worker failed (${e.message || 'no message'})`);
    };
    const rect = this.container.getBoundingClientRect();
    worker.postMessage(
      {
        type: 'init',
        canvas: offscreen,
        width: Math.max(1, Math.round(rect.width)),
        height: Math.max(1, Math.round(rect.height)),
        dpr: this.dpr,
        adaptive: this.adaptiveOn,
        throttle: 1,
      } satisfies ToWorker,
      [offscreen],
    );
  }

  private fromWorker(m: FromWorker): void {
    if (m.type === 'ready') {
      this.multisampled = m.multisampled;
    } else if (m.type === 'failed') {
      this.fallBack(`the render worker could not draw (${m.message})`);
    } else if (m.type === 'resolution') {
      this.workerRatio = m.ratio;
      if (this.handingOver) return;
      this.resolution.ratio = m.ratio;
      this.resolution.changes = m.changes;
      this.onResolution?.(m.ratio);
    } else if (m.type === 'drawn') {
      this.draws.worker = m.drawn;
      if (this.handingOver) this.handOver();
      this.onPresented?.(m.seq);
      this.drawInfo.calls = m.calls;
      this.drawInfo.triangles = m.triangles;
    } else if (m.type === 'stats') {
      const done = this.statsWaiting.get(m.id);
      this.statsWaiting.delete(m.id);
      done?.(m.stats);
    }
  }

  /** The worker has drawn a frame: its canvas is the view's from now on. */
  private handOver(): void {
    const worker = this.workerCanvas;
    const main = this.renderer;
    if (!worker || !main) return;
    this.handingOver = false;
    this.unlisten(this.canvas);
    this.controls.disconnect();
    this.canvas.remove();
    main.dispose();
    main.forceContextLoss();
    this.renderer = null;
    this.canvas = worker;
    this.controls.connect(worker);
    this.listen(worker);
    this.where = 'worker';
    this.resolution.ratio = this.workerRatio || this.resolution.settings.maxRatio;
    this.resolution.changes = 0;
    this.resize();
    this.onResolution?.(this.resolution.ratio);
  }

  /** The worker went wrong: draw on the main thread on a new canvas, as if it never was. */
  private fallBack(reason: string): void {
    if (!this.worker) return;
    this.worker.terminate();
    this.worker = null;
    this.mirror = null;
    this.workerCanvas = null;
    for (const done of this.statsWaiting.values()) done(null);
    this.statsWaiting.clear();
    this.fallback = reason;
    if (this.handingOver) {
      // the main thread still draws: the worker's canvas (under it) goes
      this.handingOver = false;
      this.container.querySelectorAll('canvas.viewport__canvas').forEach((c) => {
        if (c !== this.canvas) c.remove();
      });
      this.canvas.style.position = '';
      this.onResolution?.(this.resolution.ratio);
      return;
    }
    this.resolution.ratio = this.resolution.settings.maxRatio;
    const old = this.canvas;
    this.unlisten(old);
    this.controls.disconnect();
    const canvas = this.mainRenderer().domElement;
    canvas.classList.add('viewport__canvas');
    old.replaceWith(canvas);
    this.canvas = canvas;
    this.controls.connect(canvas);
    this.listen(canvas);
    this.resize();
    this.onResolution?.(this.resolution.ratio);
  }

  private post(m: ToWorker): void {
    this.worker?.postMessage(m);
  }

  /**
   * The worker's own figures (frames drawn, intervals and work per frame since the last reset),
   * or null when the view is drawn on the main thread.
   */
  workerStats(reset = false): Promise<WorkerStats | null> {
    if (!this.worker) return Promise.resolve(null);
    const id = ++this.statsId;
    return new Promise((resolve) => {
      this.statsWaiting.set(id, resolve);
      this.post({ type: 'stats', id, reset });
    });
  }

  /**
   * Emulate a CPU `rate` times slower in the worker (the browser test: the DevTools protocol's
   * CPU throttle does not reach workers).
   */
  setWorkerThrottle(rate: number): void {
    this.post({ type: 'throttle', rate });
  }

  /**
   * Whether the worker draws the scene (true) or only clears the canvas, each frame it would
   * have drawn (false): the frame pipeline's own floor (commit, read-back, compositing) without
   * the rasteriser's work, for the browser test to tell the draw's cost from the machine's.
   */
  setWorkerDrawsScene(on: boolean): void {
    this.post({ type: 'drawScene', on });
  }

  private listen(el: HTMLCanvasElement): void {
    el.addEventListener('pointerdown', this.onPointerDown, { capture: true });
    el.addEventListener('pointermove', this.onPointerMove);
    el.addEventListener('pointerup', this.onPointerUp);
    el.addEventListener('pointercancel', this.onPointerUp);
  }

  private unlisten(el: HTMLCanvasElement): void {
    el.removeEventListener('pointerdown', this.onPointerDown, { capture: true });
    el.removeEventListener('pointermove', this.onPointerMove);
    el.removeEventListener('pointerup', this.onPointerUp);
    el.removeEventListener('pointercancel', this.onPointerUp);
  }

  /** Frame the figure (as posed now) from a view; the target moves to its centre. */
  frame(view: ViewName | 'three-quarter' = 'three-quarter'): void {
    const rig = this.rig;
    if (rig && 'box' in rig) rig.box(_box);
    else _box.set(new Vector3(-0.4, -0.4, 0), new Vector3(0.4, 0.4, 1.8));
    frameBox(this.camera, this.controls.target, _box, view);
    this.controls.update();
  }

  /** Draw the next frame whatever changed (something drawn was changed from outside). */
  invalidate(): void {
    this.dirty = true;
  }

  setRig(rig: Figure): void {
    this.dirty = true;
    this.rig?.removeFromParent();
    for (const h of this.handles) h.dispose();
    this.handles.length = 0;
    this.rig = rig;
    this.scene.add(rig);
    if (this.worker) {
      // the worker builds the same figure from the same spec; a stick rig is drawn here
      if (rig instanceof Mannequin)
        this.post({ type: 'figure', spec: rig.spec, hasSensor: rig.hasSensor });
      else this.fallBack('only the mannequin is drawn in a worker');
    }
    if (this.editable) {
      for (let b = 0; b < rig.bones.length; b++) {
        const h = new TwistHandle(b);
        this.handles.push(h);
        this.scene.add(h);
      }
    }
    this.mirror?.refresh();
  }

  /** Place the handles at the rig's joints, showing each joint's twist. */
  updateHandles(twistRad: ArrayLike<number>): void {
    if (!this.rig) return;
    for (const h of this.handles) {
      this.rig.jointPosition(h.bone, _v);
      h.update(_v, twistRad[h.bone] as number);
    }
  }

  render(): void {
    const now = performance.now();
    const dt = this.lastRender ? (now - this.lastRender) / 1000 : 0;
    this.lastRender = now;
    const rig = this.rig;
    if (this.follow && rig && 'box' in rig && !this.drag) {
      followBox(this.camera, this.controls.target, rig.box(_box), Math.min(dt, 0.25));
    }
    this.controls.update();
    if (this.drawOnChange && !this.changed() && now - this.lastDrawMs < IDLE_REDRAW_MS) {
      this.draws.skipped++;
      this.drewLast = false;
      return;
    }
    // the interval between two frames drawn one after the other is what the draw costs
    const renderer = this.renderer;
    if (renderer) {
      if (this.adaptive && this.drewLast && this.resolution.frame(now - this.lastDrawMs)) {
        renderer.setPixelRatio(this.resolution.ratio);
        this.onResolution?.(this.resolution.ratio);
      }
      renderer.render(this.scene, this.camera);
      this.drawInfo.calls = renderer.info.render.calls;
      this.drawInfo.triangles = renderer.info.render.triangles;
    }
    if (this.worker && this.mirror) {
      // the worker draws it (and adapts the pixel ratio to its own frames)
      this.packet = this.mirror.pack(this.packet);
      this.worker.postMessage({
        type: 'frame',
        packet: this.packet,
        seq: this.draws.drawn + 1,
      } satisfies ToWorker);
    }
    this.remember();
    this.draws.drawn++;
    if (renderer) this.onPresented?.(this.draws.drawn);
    this.lastDrawMs = now;
    this.drewLast = true;
  }

  /** Whether the camera, the figure's pose or look changed since the last drawn frame. */
  private changed(): boolean {
    if (this.dirty) return true;
    const c = this.camera.matrixWorld.elements;
    const d = this.drawnCamera;
    // the follow and the orbit's damping approach their end for seconds in ever smaller steps:
    // a micrometre (or a microradian) is not a change anyone sees
    for (let i = 0; i < 16; i++)
      if (Math.abs((c[i] as number) - (d[i] as number)) > 1e-6) return true;
    if (d[16] !== this.camera.projectionMatrix.elements[0]) return true;
    const rig = this.rig;
    if (!rig) return false;
    if ('appearance' in rig && rig.appearance !== this.drawnAppearance) return true;
    const p = this.drawnPose;
    const R = rig.R;
    const s = rig.start;
    if (p.length !== R.length + s.length) return true;
    for (let i = 0; i < R.length; i++) if (R[i] !== p[i]) return true;
    for (let i = 0; i < s.length; i++) if (s[i] !== p[R.length + i]) return true;
    return false;
  }

  private remember(): void {
    this.dirty = false;
    this.drawnCamera.set(this.camera.matrixWorld.elements);
    this.drawnCamera[16] = this.camera.projectionMatrix.elements[0] as number;
    const rig = this.rig;
    if (!rig) return;
    if ('appearance' in rig) this.drawnAppearance = rig.appearance;
    if (this.drawnPose.length !== rig.R.length + rig.start.length)
      this.drawnPose = new Float64Array(rig.R.length + rig.start.length);
    this.drawnPose.set(rig.R);
    this.drawnPose.set(rig.start, rig.R.length);
  }

  /** Client (CSS pixel) coordinates of a world point. */
  toClient(world: Vector3): { x: number; y: number } {
    const rect = this.canvas.getBoundingClientRect();
    _v.copy(world).project(this.camera);
    return {
      x: rect.left + ((_v.x + 1) / 2) * rect.width,
      y: rect.top + ((1 - _v.y) / 2) * rect.height,
    };
  }

  /** Where to grab a joint's ring, in client coordinates (for tests and hints). */
  handleClientPoint(bone: number, angleRad = 0): { x: number; y: number } | null {
    const h = this.handles.find((x) => x.bone === bone);
    if (!h) return null;
    return this.toClient(h.ringPoint(angleRad, new Vector3()));
  }

  private resize(): void {
    const w = this.container.clientWidth || 1;
    const h = this.container.clientHeight || 1;
    if (this.renderer) this.renderer.setSize(w, h);
    if (this.workerCanvas) {
      this.workerCanvas.style.width = `${w}px`;
      this.workerCanvas.style.height = `${h}px`;
      this.post({ type: 'size', width: w, height: h });
    }
    this.camera.aspect = w / h;
    this.camera.updateProjectionMatrix();
    this.dirty = true;
  }

  private setRay(e: PointerEvent): void {
    const rect = this.canvas.getBoundingClientRect();
    _ndc.set(
      ((e.clientX - rect.left) / rect.width) * 2 - 1,
      -((e.clientY - rect.top) / rect.height) * 2 + 1,
    );
    this.raycaster.setFromCamera(_ndc, this.camera);
  }

  /** The pointer's angle about the vertical through a handle's joint, or null. */
  private angleAt(h: TwistHandle): number | null {
    _plane.setFromNormalAndCoplanarPoint(_up, h.position);
    if (!this.raycaster.ray.intersectPlane(_plane, _hit)) return null;
    return Math.atan2(_hit.y - h.position.y, _hit.x - h.position.x);
  }

  /** The handle under the pointer (anywhere along its ring), or null. */
  private handleAt(e: PointerEvent): TwistHandle | null {
    if (!this.editable || this.handles.length === 0) return null;
    this.setRay(e);
    const targets: Object3D[] = [];
    for (const h of this.handles) targets.push(...h.children);
    const first = this.raycaster.intersectObjects(targets, false)[0];
    return (first?.object.userData.twistHandle as TwistHandle | undefined) ?? null;
  }

  private pointerDown(e: PointerEvent): void {
    const handle = this.handleAt(e);
    if (!handle) return;
    const angle = this.angleAt(handle);
    if (angle === null) return;
    e.stopImmediatePropagation(); // not an orbit
    this.controls.enabled = false;
    this.canvas.setPointerCapture(e.pointerId);
    this.drag = {
      bone: handle.bone,
      startAngleRad: angle,
      startTwistRad: this.twistOf(handle.bone),
    };
    handle.setActive(true);
    this.dirty = true;
    this.canvas.style.cursor = 'grabbing';
  }

  private pointerMove(e: PointerEvent): void {
    if (!this.drag) {
      // hovering: say the ring can be grabbed
      this.canvas.style.cursor = this.handleAt(e) ? 'grab' : '';
      return;
    }
    const h = this.handles.find((x) => x.bone === this.drag?.bone);
    if (!h) return;
    this.setRay(e);
    const angle = this.angleAt(h);
    if (angle === null) return;
    const twist = this.drag.startTwistRad + (angle - this.drag.startAngleRad);
    this.onTwist?.(this.drag.bone, twist);
  }

  private pointerUp(e: PointerEvent): void {
    if (!this.drag) return;
    for (const h of this.handles) h.setActive(false);
    this.drag = null;
    this.dirty = true;
    this.controls.enabled = true;
    this.canvas.style.cursor = this.handleAt(e) ? 'grab' : '';
    if (this.canvas.hasPointerCapture(e.pointerId)) {
      this.canvas.releasePointerCapture(e.pointerId);
    }
  }

  dispose(): void {
    const el = this.canvas;
    this.unlisten(el);
    this.resizeObserver.disconnect();
    for (const h of this.handles) h.dispose();
    this.rig?.dispose();
    this.grid.dispose();
    this.controls.dispose();
    this.renderer?.dispose();
    this.worker?.terminate();
    this.worker = null;
    this.workerCanvas?.remove();
    for (const done of this.statsWaiting.values()) done(null);
    this.statsWaiting.clear();
    el.remove();
  }
}
