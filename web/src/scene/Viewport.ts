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
 */
import {
  AmbientLight,
  Box3,
  Color,
  DirectionalLight,
  GridHelper,
  HemisphereLight,
  PerspectiveCamera,
  Plane,
  Raycaster,
  Scene,
  Vector2,
  Vector3,
  WebGLRenderer,
  type Object3D,
} from 'three';
import { OrbitControls } from 'three/examples/jsm/controls/OrbitControls.js';
import { AdaptiveResolution } from './AdaptiveResolution';
import { frameBox, followBox, type ViewName } from './CameraFraming';
import type { Mannequin } from './Mannequin';
import type { Rig } from './Rig';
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

/** Whether WebGL is drawn by a software rasteriser here (asked once, of a throwaway context). */
export function softwareRasteriser(): boolean {
  if (software !== null) return software;
  software = false;
  try {
    const gl = document.createElement('canvas').getContext('webgl2');
    if (gl) {
      const info = gl.getExtension('WEBGL_debug_renderer_info');
      const name = String(gl.getParameter(info ? info.UNMASKED_RENDERER_WEBGL : gl.RENDERER) ?? '');
      software = /swiftshader|llvmpipe|softpipe|software/i.test(name);
      gl.getExtension('WEBGL_lose_context')?.loseContext();
    }
  } catch {
    software = false;
  }
  return software;
}

/** What the viewport draws: the stick rig or the mannequin (same pose API). */
export type Figure = Rig | Mannequin;

export interface TwistDrag {
  bone: number;
  startAngleRad: number;
  startTwistRad: number;
}

export class Viewport {
  readonly renderer: WebGLRenderer;
  readonly scene = new Scene();
  readonly camera = new PerspectiveCamera(40, 1, 0.05, 100);
  readonly controls: OrbitControls;
  readonly handles: TwistHandle[] = [];
  private readonly grid = new GridHelper(4, 16, 0x66738a, 0x3a4250);
  private readonly raycaster = new Raycaster();
  private rig: Figure | null = null;
  /** Keep the figure in view as it moves (the user's orbit is kept). */
  follow = true;
  private lastRender = 0;
  /** Draw only when something changed (the review page); false: every render() draws. */
  drawOnChange = false;
  /** Adapt the pixel ratio to the frame rate (on unless a test needs fixed pixels). */
  adaptive = true;
  readonly resolution: AdaptiveResolution;
  /** Whether the renderer multisamples (not at 2 device pixels per CSS pixel, nor in software). */
  readonly multisampled: boolean;
  /** Frames drawn and frames skipped as unchanged (for the debug readout and the tests). */
  readonly draws = { drawn: 0, skipped: 0 };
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
  ) {
    // at two device pixels per CSS pixel (a tablet) edges are fine without multisampling,
    // which costs a software or mobile rasteriser the most; the ratio is capped at 2. A software
    // rasteriser (SwiftShader, llvmpipe: what a browser falls back to on a blocklisted GPU) gets
    // none either: with it the figure took 50 ms between frames under a 4x CPU throttle, 17 ms
    // without it (bench/review-draw.ts)
    const dpr = Math.min(window.devicePixelRatio || 1, 2);
    this.renderer = new WebGLRenderer({
      antialias: dpr < 2 && !softwareRasteriser(),
      preserveDrawingBuffer: false,
    });
    this.multisampled = this.renderer.getContextAttributes()?.antialias ?? false;
    this.resolution = new AdaptiveResolution({ maxRatio: dpr });
    this.renderer.setPixelRatio(dpr);
    this.renderer.domElement.classList.add('viewport__canvas');
    container.appendChild(this.renderer.domElement);
    this.scene.background = new Color(0x20252e);
    this.camera.up.set(0, 0, 1); // the method's global frame: z up
    this.camera.position.set(2.2, -2.6, 1.7);
    this.controls = new OrbitControls(this.camera, this.renderer.domElement);
    this.controls.target.set(0, 0, 1.1);
    this.controls.enableDamping = true;
    this.controls.update();
    this.grid.rotation.x = Math.PI / 2; // GridHelper lies in xz; the floor is xy
    this.scene.add(this.grid);
    const sky = new HemisphereLight(0xdfe8ff, 0x3a3228, 1.1);
    sky.position.set(0, 0, 1);
    this.scene.add(sky);
    this.scene.add(new AmbientLight(0xffffff, 0.25));
    const sun = new DirectionalLight(0xffffff, 1.9);
    sun.position.set(2.5, -2, 4);
    this.scene.add(sun);
    const rim = new DirectionalLight(0x9fb4ff, 0.6);
    rim.position.set(-3, 2.5, 2);
    this.scene.add(rim);
    // the floor, grid and lights never move: no matrix recomposed for them per frame
    for (const o of this.scene.children) {
      o.updateMatrix();
      o.matrixAutoUpdate = false;
    }
    const el = this.renderer.domElement;
    el.addEventListener('pointerdown', this.onPointerDown, { capture: true });
    el.addEventListener('pointermove', this.onPointerMove);
    el.addEventListener('pointerup', this.onPointerUp);
    el.addEventListener('pointercancel', this.onPointerUp);
    this.resizeObserver = new ResizeObserver(() => this.resize());
    this.resizeObserver.observe(container);
    this.resize();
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
    if (this.editable) {
      for (let b = 0; b < rig.bones.length; b++) {
        const h = new TwistHandle(b);
        this.handles.push(h);
        this.scene.add(h);
      }
    }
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
    if (this.adaptive && this.drewLast && this.resolution.frame(now - this.lastDrawMs)) {
      this.renderer.setPixelRatio(this.resolution.ratio);
      this.onResolution?.(this.resolution.ratio);
    }
    this.renderer.render(this.scene, this.camera);
    this.remember();
    this.draws.drawn++;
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
    const rect = this.renderer.domElement.getBoundingClientRect();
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
    this.renderer.setSize(w, h);
    this.camera.aspect = w / h;
    this.camera.updateProjectionMatrix();
    this.dirty = true;
  }

  private setRay(e: PointerEvent): void {
    const rect = this.renderer.domElement.getBoundingClientRect();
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
    this.renderer.domElement.setPointerCapture(e.pointerId);
    this.drag = {
      bone: handle.bone,
      startAngleRad: angle,
      startTwistRad: this.twistOf(handle.bone),
    };
    handle.setActive(true);
    this.dirty = true;
    this.renderer.domElement.style.cursor = 'grabbing';
  }

  private pointerMove(e: PointerEvent): void {
    if (!this.drag) {
      // hovering: say the ring can be grabbed
      this.renderer.domElement.style.cursor = this.handleAt(e) ? 'grab' : '';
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
    this.renderer.domElement.style.cursor = this.handleAt(e) ? 'grab' : '';
    if (this.renderer.domElement.hasPointerCapture(e.pointerId)) {
      this.renderer.domElement.releasePointerCapture(e.pointerId);
    }
  }

  dispose(): void {
    const el = this.renderer.domElement;
    el.removeEventListener('pointerdown', this.onPointerDown, { capture: true });
    el.removeEventListener('pointermove', this.onPointerMove);
    el.removeEventListener('pointerup', this.onPointerUp);
    el.removeEventListener('pointercancel', this.onPointerUp);
    this.resizeObserver.disconnect();
    for (const h of this.handles) h.dispose();
    this.rig?.dispose();
    this.grid.dispose();
    this.controls.dispose();
    this.renderer.dispose();
    el.remove();
  }
}
