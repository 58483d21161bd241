/**
 * The session's player, in the three.js examples' shape: one object that owns the viewport (when
 * the browser gives WebGL), the rig, the timeline strip, the playback clock and the animation
 * loop. The page creates it with a solved take, sets the twist tracks and (live) a pose, and
 * disposes it; `update(dtS)` is one step of the loop (tests may call it without the loop).
 * Nothing is allocated per frame.
 */
import { clipTime, type ClipPose } from '../mocap/clipPose';
import { RELIABLE_THRESHOLD } from '../mocap/reliability';
import type { Solved } from '../mocap/solve';
import type { TwistTrack } from '../mocap/twist';
import { Playback } from './Playback';
import { CLIP_BONE_COLOR, Rig } from './Rig';
import { Mannequin } from './Mannequin';
import type { RigSpec } from './Rig';
import { Timeline } from './Timeline';
import { Viewport } from './Viewport';

/** What the page shows beside the view, sent at most every UI_INTERVAL_MS. */
export interface PlayerClock {
  time: number; // s from the take's first frame
  playing: boolean;
  speed: number; // × real time
  twist: readonly number[]; // rad per bone at that time
  /** The figure as shown: the root's height and the lowest joint's, m above the grid (z = 0);
   * null without a 3D view. */
  heights: { rootM: number; lowestM: number } | null;
}

export interface PlayerTake {
  t: Float64Array; // s, frame times
  solved: Solved;
  spec: RigSpec;
  /** Per bone: whether it has a calibrated sensor (the others are drawn muted). */
  hasSensor?: readonly boolean[];
}

const UI_INTERVAL_MS = 100;
const MAX_STEP_S = 0.25; // a backgrounded tab does not jump the clock further
const CLIP_BESIDE_M = 0.9; // m along +y (the actor's left): where a clip plays beside the take

export class SessionPlayer {
  readonly playback: Playback;
  /** null when the browser gave no WebGL: everything else still plays. */
  readonly viewport: Viewport | null = null;
  /** Why there is no 3D view, for a person; null when there is one. */
  readonly glError: string | null = null;
  /** The twist about the vertical per bone at the current time, rad. */
  readonly twist: Float64Array;
  /** A live pose (x, y, z, w per bone) shown instead of the take while set. */
  livePose: Float32Array | null = null;
  /** An imported clip, played through its time map instead of the take or beside it. */
  clip: ClipPose | null = null;
  /** The clip time shown now (s on the clip's clock, through its time map), or null. */
  clipSourceS: number | null = null;
  /** A twist ring was dragged (edit links): bone index, twist in rad. */
  onTwist: ((bone: number, twistRad: number) => void) | null = null;
  /** The clock for the page's controls, throttled to UI_INTERVAL_MS. */
  onClock: ((clock: PlayerClock) => void) | null = null;

  private readonly rig: Mannequin | null = null;
  private clipRig: Rig | null = null; // made the first time a clip plays beside the take
  private readonly noTwist: Float64Array; // a clip's keys carry their whole rotation
  private readonly timeline: Timeline;
  private tracks: readonly TwistTrack[] = [];
  private raf = 0;
  private lastMs = 0;
  private lastUiMs = 0;

  constructor(
    viewportHost: HTMLElement,
    timelineCanvas: HTMLCanvasElement,
    private readonly take: PlayerTake,
    editable: boolean,
  ) {
    this.playback = new Playback(take.t);
    this.twist = new Float64Array(take.spec.names.length);
    this.noTwist = new Float64Array(take.spec.names.length);
    try {
      const viewport = new Viewport(viewportHost, editable);
      const rig = new Mannequin(take.spec, { hasSensor: take.hasSensor });
      viewport.setRig(rig);
      viewport.twistOf = (b) => this.twist[b] as number;
      viewport.onTwist = (b, theta) => this.onTwist?.(b, theta);
      this.viewport = viewport;
      this.rig = rig;
    } catch (e) {
      this.glError =
        'The 3D view needs WebGL, which this browser did not give ' +
        `(${e instanceof Error ? e.message : String(e)}).`;
    }
    this.timeline = new Timeline(timelineCanvas, take.t, take.solved.reliability, (t) =>
      this.playback.seek(t),
    );
  }

  /** The absolute time on the take's clock, s (where a twist key goes). */
  get timeS(): number {
    return this.playback.start + this.playback.time;
  }

  /** The twist tracks per bone (in the rig's order) and the key times to tick, s. */
  setTwist(tracks: readonly TwistTrack[], keyTimesS: readonly number[]): void {
    this.tracks = tracks;
    this.timeline.setKeys(keyTimesS.map((t) => t - this.playback.start));
  }

  /** Starts the animation loop (requestAnimationFrame). */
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

  /** One step: advance the clock by dtS, pose the rig, draw the view and the timeline. */
  update(dtS: number, nowMs = performance.now()): void {
    const { playback, twist, take } = this;
    playback.tick(dtS);
    const frame = playback.frame();
    const tAbs = this.timeS;
    for (let b = 0; b < twist.length; b++) twist[b] = this.tracks[b]?.at(tAbs) ?? 0;
    const { rig, viewport, clip } = this;
    this.clipSourceS = clip ? clipTime(clip.timeMap, tAbs, playback.start) : null;
    const clipFrame =
      clip && clip.frames > 0
        ? Math.min(Math.max(Math.round((this.clipSourceS ?? 0) * clip.fps), 0), clip.frames - 1)
        : -1;
    if (this.clipRig) this.clipRig.visible = Boolean(clip?.beside);
    if (viewport && clip?.beside && clipFrame >= 0) {
      if (!this.clipRig) {
        this.clipRig = new Rig(take.spec, CLIP_BONE_COLOR);
        this.clipRig.position.set(0, CLIP_BESIDE_M, 0);
        viewport.scene.add(this.clipRig);
      }
      this.clipRig.setPose(clip.quat, clipFrame, this.noTwist);
    }
    if (rig && viewport) {
      if (this.livePose) rig.setPose(this.livePose, 0, twist);
      else if (clip && !clip.beside && clipFrame >= 0)
        rig.setPose(clip.quat, clipFrame, this.noTwist);
      else if (take.solved.n > 0) {
        const reliable = (take.solved.reliability[frame] ?? 1) >= RELIABLE_THRESHOLD;
        rig.setPose(take.solved.quat, frame, twist, reliable);
      }
      viewport.updateHandles(twist);
      viewport.render();
    }
    this.timeline.setTime(playback.time);
    this.timeline.draw();
    if (this.onClock && nowMs - this.lastUiMs > UI_INTERVAL_MS) {
      this.lastUiMs = nowMs;
      this.onClock({
        time: playback.time,
        playing: playback.playing,
        speed: playback.speed,
        twist: Array.from(twist),
        heights: this.heights(),
      });
    }
  }

  /** The screen point of a bone's twist ring at an angle (browser tests drag it), or null. */
  handlePoint(bone: string, angleRad = 0): { x: number; y: number } | null {
    const b = this.take.spec.names.indexOf(bone);
    return b < 0 || !this.viewport ? null : this.viewport.handleClientPoint(b, angleRad);
  }

  /** The root's height and the lowest joint's (start or end of any bone), m; null without a
   * view or without frames to pose. */
  heights(): { rootM: number; lowestM: number } | null {
    const rig = this.rig;
    if (!rig || rig.start.length < 3 || (this.take.solved.n === 0 && !this.livePose)) return null;
    let lowest = Infinity;
    for (let i = 2; i < rig.start.length; i += 3) {
      lowest = Math.min(lowest, rig.start[i] as number, rig.end[i] as number);
    }
    return { rootM: rig.start[2] as number, lowestM: lowest };
  }

  /** Every bone's end (x, y, z, metres) as the view shows it now, or null without a view. */
  boneEnds(): number[] | null {
    return this.rig ? Array.from(this.rig.end) : null;
  }

  /** The clip's bone ends (x, y, z, metres) where it plays beside the take, or null. */
  clipBoneEnds(): number[] | null {
    return this.clipRig?.visible ? Array.from(this.clipRig.end) : null;
  }

  dispose(): void {
    cancelAnimationFrame(this.raf);
    this.clipRig?.dispose();
    this.raf = 0;
    this.timeline.dispose();
    this.viewport?.dispose();
    this.onTwist = null;
    this.onClock = null;
  }
}
