/**
 * The playback clock: time in the recording, play/pause, speed, and the frame at a time
 * (frames need not be evenly spaced: the 555 drifts). Allocates nothing per tick.
 */

export class Playback {
  time = 0; // s, from t[0]
  playing = false;
  speed = 1; // x real time
  loop = true;
  /**
   * s from t[0]: the clock stays at or before it (frames after it are still loading); playing
   * holds there until it moves on. Infinity: the whole take.
   */
  limit = Infinity;
  private lastFrame = 0;

  constructor(readonly t: Float64Array) {}

  get start(): number {
    return this.t.length ? (this.t[0] as number) : 0;
  }

  get duration(): number {
    const n = this.t.length;
    return n ? (this.t[n - 1] as number) - (this.t[0] as number) : 0;
  }

  /** Advance by a wall-clock step (s) while playing. */
  tick(dtS: number): void {
    if (!this.playing) return;
    this.time += dtS * this.speed;
    if (this.time > this.limit && this.limit < this.duration) this.time = this.limit;
    else if (this.time > this.duration) {
      if (this.loop) this.time = 0;
      else {
        this.time = this.duration;
        this.playing = false;
      }
    }
  }

  seek(timeS: number): void {
    this.time = Math.min(Math.max(timeS, 0), this.duration, this.limit);
  }

  /** Index of the last frame at or before the current time (near the last answer: O(1) in play). */
  frame(): number {
    const t = this.t;
    const n = t.length;
    if (n === 0) return 0;
    const target = this.start + this.time;
    let i = this.lastFrame < n ? this.lastFrame : 0;
    if ((t[i] as number) > target) {
      let lo = 0;
      let hi = i;
      while (hi - lo > 1) {
        const mid = (lo + hi) >> 1;
        if ((t[mid] as number) <= target) lo = mid;
        else hi = mid;
      }
      i = lo;
    } else {
      let steps = 0;
      while (i + 1 < n && (t[i + 1] as number) <= target && steps < 8) {
        i++;
        steps++;
      }
      if (i + 1 < n && (t[i + 1] as number) <= target) {
        let lo = i;
        let hi = n - 1;
        if ((t[hi] as number) <= target) lo = hi;
        while (hi - lo > 1) {
          const mid = (lo + hi) >> 1;
          if ((t[mid] as number) <= target) lo = mid;
          else hi = mid;
        }
        i = lo;
      }
    }
    this.lastFrame = i;
    return i;
  }
}
