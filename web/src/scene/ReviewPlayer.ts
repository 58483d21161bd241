/**
 * The review page's player (view links): one object that owns the viewport with the mannequin,
 * the review timeline, the playback clock (speed, a loop range, frame steps) and the animation
 * loop; `update(dtS)` is one step, `dispose()` ends it. No edit affordance: no twist handles.
 * Nothing is allocated per frame, and nothing in the page re-renders per frame: `onClock` is
 * called when the state changes (play, pause, speed, loop, follow, a seek), `onTime` at most
 * ten times a second with the time (for a text the page writes itself). A take still loading
 * (session/progressiveFrames.ts) plays up to what is in: `setLoaded` moves that limit.
 * The first frame drawn with a pose sets the performance mark `accmocap:first-pose`.
 */
import { RELIABLE_THRESHOLD } from '../mocap/reliability';
import type { SolveBone, Solved } from '../mocap/solve';
import type { TwistTrack } from '../mocap/twist';
import type { ViewName } from './CameraFraming';
import { Mannequin } from './Mannequin';
import { Playback } from './Playback';
import { ReviewTimeline, type LoopRange } from './ReviewTimeline';
import type { RigSpec } from './Rig';
import { Viewport } from './Viewport';

export interface ReviewClock {
  time: number; // s from the take's first frame
  frame: number;
  playing: boolean;
  speed: number;
  loop: LoopRange | null;
  follow: boolean;
  /** The 3D view's resolution as a share of the device's (adaptive: lower when frames ran late). */
  resolution: number;
  /** Where the 3D view is drawn: in a worker (OffscreenCanvas) or on the main thread. */
  renderer: 'worker' | 'main';
}

export interface ReviewTake {
  t: Float64Array;
  columns: readonly ArrayLike<number>[];
  solved: Solved;
  spec: RigSpec;
  bones: readonly SolveBone[];
  /** Frames in so far (default: all of t). */
  loaded?: number;
  /** Draw in a worker where the browser can (default true; false: on the main thread). */
  worker?: boolean;
}

export const FIRST_POSE_MARK = 'accmocap:first-pose';
const UI_INTERVAL_MS = 100;
const SAMPLES = 1024;
const MAX_STEP_S = 0.25;

export class ReviewPlayer {
  readonly playback: Playback;
  readonly viewport: Viewport | null = null;
  readonly mannequin: Mannequin | null = null;
  readonly glError: string | null = null;
  readonly timeline: ReviewTimeline;
  readonly twist: Float64Array;
  onClock: ((clock: ReviewClock) => void) | null = null;
  /** The time (s from the first frame), at most every 100 ms while it moves. */
  onTime: ((timeS: number) => void) | null = null;
  /** Frames drawn and the time spent in update (ms), for the benchmark. */
  readonly stats = { frames: 0, updateMs: 0 };
  /**
   * The last SAMPLES animation frames, for the browser test and the benchmark: the main
   * thread's work in the frame callback (ms) and the interval since the previous callback (ms),
   * in rings written at `samples.next % SAMPLES`.
   */
  readonly samples = {
    workMs: new Float32Array(SAMPLES),
    intervalMs: new Float32Array(SAMPLES),
    next: 0,
  };
  /** false: everything but the WebGL draw (to tell our work from the rasteriser's). */
  renderScene = true;
  private tracks: readonly TwistTrack[] = [];
  private raf = 0;
  private lastMs = 0;
  private lastUiMs = 0;
  private framed = false;
  private posed = false;
  private wasPlaying = false;
  private lastTime = NaN;
  private loadedFrames: number;

  constructor(
    viewportHost: HTMLElement,
    timelineCanvas: HTMLCanvasElement,
    private readonly take: ReviewTake,
  ) {
    this.playback = new Playback(take.t);
    this.playback.loop = true;
    this.twist = new Float64Array(take.spec.names.length);
    try {
      // drawn in a worker where the browser can: the main thread keeps the clock, the pose, the
      // camera and the page, and never waits for the rasteriser (issue 15)
      const viewport = new Viewport(viewportHost, false, { worker: take.worker ?? true });
      const mannequin = new Mannequin(take.spec, {
        hasSensor: take.bones.map((b) => b.sensor >= 0),
      });
      viewport.setRig(mannequin);
      // playing redraws every frame anyway; paused, a still view costs nothing
      viewport.drawOnChange = true;
      viewport.onResolution = () => this.emit(performance.now());
      this.viewport = viewport;
      this.mannequin = mannequin;
    } catch (e) {
      this.glError =
        'The 3D view needs WebGL, which this browser did not give ' +
        `(${e instanceof Error ? e.message : String(e)}).`;
    }
    this.timeline = new ReviewTimeline(timelineCanvas, take.t, take.solved.reliability);
    this.loadedFrames = take.t.length;
    this.setLoaded(take.loaded ?? take.t.length);
    this.timeline.onScrub = (t) => {
      this.playback.seek(t);
      this.emit(performance.now());
    };
    this.timeline.onLoop = (range) => {
      if (range && this.playback.time < range.a) this.playback.seek(range.a);
      this.emit(performance.now());
    };
  }

  /** Frames 0 .. n − 1 are in (and solved): play and scrub up to them, dim the rest. */
  setLoaded(n: number): void {
    const { t } = this.take;
    const all = n >= t.length;
    this.loadedFrames = Math.min(n, t.length);
    const limit = all || n < 1 ? Infinity : (t[n - 1] as number) - this.playback.start;
    this.playback.limit = n < 1 ? 0 : limit;
    this.timeline.setLoaded(this.playback.limit, this.take.solved.reliability);
  }

  get loaded(): number {
    return this.loadedFrames;
  }

  get timeS(): number {
    return this.playback.start + this.playback.time;
  }

  setTwist(tracks: readonly TwistTrack[]): void {
    this.tracks = tracks;
  }

  /** Comments' times on the take's clock (absolute, s), shown as pins. */
  setComments(timesS: readonly number[]): void {
    const t0 = this.playback.start;
    this.timeline.setMarks(
      timesS.map((t) => t - t0),
      [],
    );
  }

  toggle(): void {
    const p = this.playback;
    if (!p.playing && p.time >= p.duration) p.seek(this.timeline.loop?.a ?? 0);
    p.playing = !p.playing;
    this.emit(performance.now());
  }

  setSpeed(speed: number): void {
    this.playback.speed = speed;
    this.emit(performance.now());
  }

  /** One frame back (−1) or on (+1), paused. */
  step(by: number): void {
    const p = this.playback;
    p.playing = false;
    const i = Math.min(Math.max(p.frame() + by, 0), Math.max(this.take.t.length - 1, 0));
    p.seek(((this.take.t[i] as number) ?? p.start) - p.start);
    this.emit(performance.now());
  }

  setLoop(range: LoopRange | null): void {
    this.timeline.loop = range;
    this.emit(performance.now());
  }

  view(name: ViewName | 'three-quarter'): void {
    this.viewport?.frame(name);
  }

  /** Show each sensor on its bone, and optionally its measured gravity. */
  showSensors(sensors: boolean, gravity = false): void {
    this.mannequin?.showSensors(sensors, gravity); // a new look: the viewport draws again
  }

  setFollow(on: boolean): void {
    if (this.viewport) this.viewport.follow = on;
    this.emit(performance.now());
  }

  start(): void {
    if (this.raf) return;
    this.lastMs = performance.now();
    const loop = (nowMs: number) => {
      const begin = performance.now();
      this.raf = requestAnimationFrame(loop);
      this.update(Math.min((nowMs - this.lastMs) / 1000, MAX_STEP_S), nowMs);
      const s = this.samples;
      const k = s.next % SAMPLES;
      s.workMs[k] = performance.now() - begin;
      s.intervalMs[k] = nowMs - this.lastMs;
      s.next++;
      this.lastMs = nowMs;
    };
    this.raf = requestAnimationFrame(loop);
  }

  update(dtS: number, nowMs = performance.now()): void {
    const t0 = performance.now();
    const { playback, twist, take } = this;
    playback.tick(dtS);
    const range = this.timeline.loop;
    if (range && playback.playing && (playback.time > range.b || playback.time < range.a))
      playback.seek(range.a);
    const frame = playback.frame();
    const tAbs = this.timeS;
    for (let b = 0; b < twist.length; b++) twist[b] = this.tracks[b]?.at(tAbs) ?? 0;
    const { mannequin, viewport } = this;
    if (mannequin && viewport) {
      if (take.solved.n > 0 && this.loadedFrames > 0) {
        const reliable = (take.solved.reliability[frame] ?? 1) >= RELIABLE_THRESHOLD;
        mannequin.setPose(take.solved.quat, frame, twist, reliable || take.columns.length > 0);
        if (take.columns.length > 0) mannequin.setReadings(take.columns, frame, take.bones);
      }
      if (!this.framed) {
        viewport.frame('three-quarter');
        this.framed = true;
      }
      if (this.renderScene) {
        if (!this.posed && this.loadedFrames > 0) {
          // the first frame with a pose: marked when it is on the canvas (in a worker, when
          // the worker has drawn it)
          this.posed = true;
          const after = viewport.draws.drawn;
          const detail = { loaded: this.loadedFrames, total: take.t.length };
          viewport.onPresented = (drawn) => {
            if (drawn <= after) return;
            viewport.onPresented = null;
            performance.mark(FIRST_POSE_MARK, { detail });
          };
        }
        viewport.render();
      }
    }
    this.timeline.setTime(playback.time);
    this.timeline.draw();
    this.stats.frames++;
    this.stats.updateMs += performance.now() - t0;
    // the page hears of a change of state (the take ended), and of the time now and then
    if (playback.playing !== this.wasPlaying) this.emit(nowMs);
    else if (
      this.onTime &&
      playback.time !== this.lastTime &&
      nowMs - this.lastUiMs >= UI_INTERVAL_MS
    ) {
      this.lastUiMs = nowMs;
      this.lastTime = playback.time;
      this.onTime(playback.time);
    }
  }

  /** Tell onClock and onTime the state now (once they are set). */
  announce(): void {
    this.emit(performance.now());
  }

  private emit(nowMs: number): void {
    const p = this.playback;
    this.wasPlaying = p.playing;
    this.lastUiMs = nowMs;
    this.lastTime = p.time;
    this.onTime?.(p.time);
    if (!this.onClock) return;
    this.onClock({
      time: p.time,
      frame: p.frame(),
      playing: p.playing,
      speed: p.speed,
      loop: this.timeline.loop,
      follow: this.viewport?.follow ?? false,
      resolution: this.viewport
        ? this.viewport.resolution.ratio / this.viewport.resolution.settings.maxRatio
        : 1,
      renderer: this.viewport?.where ?? 'main',
    });
  }

  dispose(): void {
    cancelAnimationFrame(this.raf);
    this.raf = 0;
    this.timeline.dispose();
    this.viewport?.dispose();
    this.onClock = null;
    this.onTime = null;
  }
}
