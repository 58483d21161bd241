/**
 * The review page's player (view links): one object that owns the viewport with the mannequin,
 * the review timeline, the playback clock (speed, a loop range, frame steps) and the animation
 * loop; `update(dtS)` is one step, `dispose()` ends it. No edit affordance: no twist handles.
 * Nothing is allocated per frame.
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
}

export interface ReviewTake {
  t: Float64Array;
  columns: readonly ArrayLike<number>[];
  solved: Solved;
  spec: RigSpec;
  bones: readonly SolveBone[];
}

const UI_INTERVAL_MS = 100;
const MAX_STEP_S = 0.25;

export class ReviewPlayer {
  readonly playback: Playback;
  readonly viewport: Viewport | null = null;
  readonly mannequin: Mannequin | null = null;
  readonly glError: string | null = null;
  readonly timeline: ReviewTimeline;
  readonly twist: Float64Array;
  onClock: ((clock: ReviewClock) => void) | null = null;
  /** Frames drawn and the time spent in update (ms), for the benchmark. */
  readonly stats = { frames: 0, updateMs: 0 };
  private tracks: readonly TwistTrack[] = [];
  private raf = 0;
  private lastMs = 0;
  private lastUiMs = 0;
  private framed = false;

  constructor(
    viewportHost: HTMLElement,
    timelineCanvas: HTMLCanvasElement,
    private readonly take: ReviewTake,
  ) {
    this.playback = new Playback(take.t);
    this.playback.loop = true;
    this.twist = new Float64Array(take.spec.names.length);
    try {
      const viewport = new Viewport(viewportHost, false);
      const mannequin = new Mannequin(take.spec, {
        hasSensor: take.bones.map((b) => b.sensor >= 0),
      });
      viewport.setRig(mannequin);
      this.viewport = viewport;
      this.mannequin = mannequin;
    } catch (e) {
      this.glError =
        'The 3D view needs WebGL, which this browser did not give ' +
        `(${e instanceof Error ? e.message : String(e)}).`;
    }
    this.timeline = new ReviewTimeline(timelineCanvas, take.t, take.solved.reliability);
    this.timeline.onScrub = (t) => {
      this.playback.seek(t);
      this.emit(performance.now(), true);
    };
    this.timeline.onLoop = (range) => {
      if (range && this.playback.time < range.a) this.playback.seek(range.a);
      this.emit(performance.now(), true);
    };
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
    this.emit(performance.now(), true);
  }

  setSpeed(speed: number): void {
    this.playback.speed = speed;
    this.emit(performance.now(), true);
  }

  /** One frame back (−1) or on (+1), paused. */
  step(by: number): void {
    const p = this.playback;
    p.playing = false;
    const i = Math.min(Math.max(p.frame() + by, 0), Math.max(this.take.t.length - 1, 0));
    p.seek(((this.take.t[i] as number) ?? p.start) - p.start);
    this.emit(performance.now(), true);
  }

  setLoop(range: LoopRange | null): void {
    this.timeline.loop = range;
    this.emit(performance.now(), true);
  }

  view(name: ViewName | 'three-quarter'): void {
    this.viewport?.frame(name);
  }

  setFollow(on: boolean): void {
    if (this.viewport) this.viewport.follow = on;
    this.emit(performance.now(), true);
  }

  start(): void {
    if (this.raf) return;
    this.lastMs = performance.now();
    const loop = (nowMs: number) => {
      this.raf = requestAnimationFrame(loop);
      this.update(Math.min((nowMs - this.lastMs) / 1000, MAX_STEP_S), nowMs);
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
      if (take.solved.n > 0) {
        const reliable = (take.solved.reliability[frame] ?? 1) >= RELIABLE_THRESHOLD;
        mannequin.setPose(take.solved.quat, frame, twist, reliable || take.columns.length > 0);
        if (take.columns.length > 0) mannequin.setReadings(take.columns, frame, take.bones);
      }
      if (!this.framed) {
        viewport.frame('three-quarter');
        this.framed = true;
      }
      viewport.render();
    }
    this.timeline.setTime(playback.time);
    this.timeline.draw();
    this.stats.frames++;
    this.stats.updateMs += performance.now() - t0;
    this.emit(nowMs, false);
  }

  private emit(nowMs: number, force: boolean): void {
    if (!this.onClock || (!force && nowMs - this.lastUiMs < UI_INTERVAL_MS)) return;
    this.lastUiMs = nowMs;
    const p = this.playback;
    this.onClock({
      time: p.time,
      frame: p.frame(),
      playing: p.playing,
      speed: p.speed,
      loop: this.timeline.loop,
      follow: this.viewport?.follow ?? false,
    });
  }

  dispose(): void {
    cancelAnimationFrame(this.raf);
    this.raf = 0;
    this.timeline.dispose();
    this.viewport?.dispose();
    this.onClock = null;
  }
}
