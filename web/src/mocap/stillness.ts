/**
 * Pose capture for the mounting calibration (DESIGN.md section 2, item 2): a pose is taken by
 * itself once the sensors of a chain have been still for a second. Frames are pushed one by one
 * (g, 15 values); the detector keeps the last `windowFrames` of each watched sensor in a ring
 * buffer (allocated once) and reports the window's means when every watched sensor's readings
 * wandered less than MAX_POSE_STD_G on every axis, and the pose differs from the one before by
 * at least `minChangeDeg` (so holding the first pose does not count as the second).
 */
import { MAX_POSE_STD_G, angleDeg } from './mounting';

export interface StillPose {
  means: Float64Array; // 3 per watched sensor, g
  stdG: Float64Array; // per watched sensor, the largest per-axis standard deviation, g
  samples: Float64Array; // the window's frames, 3 per watched sensor per frame (g), oldest first
}

/**
 * Why the progress is where it is, so a page never shows it falling back unexplained:
 * filling (holding still, counting up), moved (the count started again: a sensor wandered),
 * same_as_before (still for the full second, but in the pose already taken).
 */
export type StillState = 'filling' | 'moved' | 'same_as_before';

export class StillDetector {
  /** What the last frame did to the progress. */
  state: StillState = 'filling';
  private readonly ring: Float64Array;
  private count = 0;
  private head = 0;
  private previous: Float64Array | null = null;
  private readonly means: Float64Array;
  private readonly stds: Float64Array;

  constructor(
    readonly sensors: readonly number[],
    readonly windowFrames: number,
    readonly maxStdG = MAX_POSE_STD_G,
    readonly minChangeDeg = 35,
  ) {
    this.ring = new Float64Array(windowFrames * sensors.length * 3);
    this.means = new Float64Array(sensors.length * 3);
    this.stds = new Float64Array(sensors.length);
  }

  /** The pose the next one must differ from (null: any pose). */
  setPrevious(means: Float64Array | null): void {
    this.previous = means ? Float64Array.from(means) : null;
    this.reset();
  }

  reset(): void {
    this.count = 0;
    this.head = 0;
    this.state = 'filling';
  }

  /** How still the watched sensors are now: the largest std (g) over the window so far. */
  get wanderG(): number {
    let m = 0;
    for (let i = 0; i < this.stds.length; i++) m = Math.max(m, this.stds[i] as number);
    return m;
  }

  /** 0..1: how much of the still second is filled. */
  get progress(): number {
    return this.count / this.windowFrames;
  }

  /** One frame of 15 values in g; a still, new pose when one is complete, else null. */
  push(values: ArrayLike<number>): StillPose | null {
    const S = this.sensors.length;
    const row = this.head * S * 3;
    for (let k = 0; k < S; k++) {
      const s = this.sensors[k] as number;
      this.ring[row + 3 * k] = values[3 * s] as number;
      this.ring[row + 3 * k + 1] = values[3 * s + 1] as number;
      this.ring[row + 3 * k + 2] = values[3 * s + 2] as number;
    }
    this.head = (this.head + 1) % this.windowFrames;
    if (this.count < this.windowFrames) this.count++;
    const n = this.count;
    let still = true;
    for (let k = 0; k < S; k++) {
      let worst = 0;
      for (let a = 0; a < 3; a++) {
        let sum = 0;
        for (let i = 0; i < n; i++) sum += this.ring[i * S * 3 + 3 * k + a] as number;
        const mean = sum / n;
        let ss = 0;
        for (let i = 0; i < n; i++) {
          const d = (this.ring[i * S * 3 + 3 * k + a] as number) - mean;
          ss += d * d;
        }
        this.means[3 * k + a] = mean;
        worst = Math.max(worst, Math.sqrt(ss / n));
      }
      this.stds[k] = worst;
      if (worst > this.maxStdG) still = false;
    }
    if (!still) {
      // start the second again from this frame: the pose must be held, not passed through
      if (n > 0.25 * this.windowFrames) this.state = 'moved';
      this.ring.copyWithin(0, row, row + S * 3);
      this.head = 1 % this.windowFrames;
      this.count = 1;
      return null;
    }
    if (n > 0.25 * this.windowFrames && this.state === 'moved') this.state = 'filling';
    if (n < this.windowFrames) return null;
    if (this.previous) {
      for (let k = 0; k < S; k++) {
        const p = this.previous.subarray(3 * k, 3 * k + 3);
        const m = this.means.subarray(3 * k, 3 * k + 3);
        if (angleDeg(p, m) < this.minChangeDeg) {
          this.state = 'same_as_before';
          return null;
        }
      }
    }
    this.state = 'filling';
    const samples = new Float64Array(n * S * 3);
    for (let i = 0; i < n; i++) {
      const src = ((this.head + i) % this.windowFrames) * S * 3;
      samples.set(this.ring.subarray(src, src + S * 3), i * S * 3);
    }
    return { means: Float64Array.from(this.means), stdG: Float64Array.from(this.stds), samples };
  }
}
