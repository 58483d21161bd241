/**
 * Adaptive resolution for the 3D view (issue 15): the pixel ratio the renderer draws at, lowered
 * a step when drawn frames come late and raised a step when they have kept time for a while,
 * between a floor (where the figure still reads: limbs a few pixels wide on a tablet) and the
 * device's ratio (capped at 2). A software or tablet rasteriser spends the frame on pixels, so
 * this is what holds the frame rate when the draw is too big for the frame.
 *
 * Pure: feed it the interval before each drawn frame (ms); it says when the ratio changes.
 * Frames not drawn (paused, nothing changed) must not be fed: their gaps are not the draw's.
 */

export interface AdaptiveResolutionSettings {
  /** Highest ratio (device pixels per CSS pixel), usually min(devicePixelRatio, 2). */
  maxRatio: number;
  /** Lowest ratio; the figure must still read at it. */
  minRatio: number;
  /** Target frame interval (ms). */
  targetMs: number;
  /** Drawn frames per decision. */
  window: number;
  /** Factor per step down (a step up divides by it). */
  step: number;
  /** Windows on time before a step up is tried (ms of good frames ≈ window · targetMs · this). */
  patience: number;
  /**
   * The share of a window's frames that may stutter (come a vsync late) before a step down; a
   * step up needs windows with none.
   */
  stutters: number;
}

export const ADAPTIVE_DEFAULTS: Omit<AdaptiveResolutionSettings, 'maxRatio'> = {
  minRatio: 0.5,
  targetMs: 1000 / 60,
  window: 20,
  step: 0.8,
  patience: 6,
  stutters: 0.05,
};

export class AdaptiveResolution {
  readonly settings: AdaptiveResolutionSettings;
  /** The ratio to draw at now. */
  ratio: number;
  /** Changes so far (for the debug readout and the tests). */
  changes = 0;
  private readonly intervals: Float32Array;
  /** medianOf's scratch, as long as a window (no allocation per frame). */
  private readonly sorted: Float32Array;
  private count = 0;
  private goodWindows = 0;
  /** Ratios found too slow: a step up never goes back to one within this many windows. */
  private tooSlowAt = Infinity;
  private tooSlowAge = 0;
  /** The ratio before the last step up, until the next window says it kept time (0: none). */
  private upFrom = 0;

  constructor(settings: Partial<AdaptiveResolutionSettings> & { maxRatio: number }) {
    this.settings = { ...ADAPTIVE_DEFAULTS, ...settings };
    this.settings.minRatio = Math.min(this.settings.minRatio, this.settings.maxRatio);
    this.ratio = this.settings.maxRatio;
    this.intervals = new Float32Array(this.settings.window);
    this.sorted = new Float32Array(this.settings.window);
  }

  /** The interval (ms) before a drawn frame; true when `ratio` changed. Allocates nothing. */
  frame(intervalMs: number): boolean {
    const s = this.settings;
    this.intervals[this.count++] = intervalMs;
    if (this.count < s.window) return false;
    this.count = 0;
    this.tooSlowAge++;
    const median = medianOf(this.intervals, this.sorted);
    // a vsync step late (at 60 Hz: 33 ms instead of 16.7) is what a viewer sees as a stutter:
    // the window is too slow when most frames are late, and also when the median keeps time
    // but more than one frame in twenty stutters (a draw just over the frame, every few frames:
    // the 95th percentile a vsync late). It was one in ten, with a window on time at one
    // stutter: the ratio then rested where about one frame in twenty stuttered, the p95 on the
    // edge, and under load the figure's p95 was 33 ms while the ratio stood above its floor
    const lateAt = 1.25 * s.targetMs;
    const late = countOver(this.sorted, lateAt);
    if (median > lateAt || late > s.window * s.stutters) {
      this.goodWindows = 0;
      if (this.ratio <= s.minRatio) return false;
      this.tooSlowAt = this.ratio;
      this.tooSlowAge = 0;
      // a step up that came late goes back where it was; otherwise the draw's cost goes with
      // the pixels (ratio²), so far too late steps further, up to sqrt(1/3) at once
      const back = this.upFrom;
      this.upFrom = 0;
      if (back > 0) return this.set(Math.max(s.minRatio, back));
      const factor = Math.min(s.step, Math.max(0.577, Math.sqrt(s.targetMs / median)));
      return this.set(Math.max(s.minRatio, this.ratio * factor));
    }
    this.upFrom = 0;
    // a window keeps time when its median is on time and no frame stutters
    if (median > 1.1 * s.targetMs || late > 0 || this.ratio >= s.maxRatio) {
      this.goodWindows = 0;
      return false;
    }
    if (++this.goodWindows < s.patience) return false;
    this.goodWindows = 0;
    const up = Math.min(s.maxRatio, this.ratio / s.step);
    // the ratio that was too slow is tried again only after a long while (the load may change)
    if (up >= this.tooSlowAt - 1e-9 && this.tooSlowAge < 8 * s.patience) return false;
    const from = this.ratio;
    const changed = this.set(up);
    if (changed) this.upFrom = from;
    return changed;
  }

  private set(ratio: number): boolean {
    // snap to 1/64 so the canvas size does not creep on rounding
    const r = Math.round(ratio * 64) / 64;
    if (r === this.ratio) return false;
    this.ratio = r;
    this.changes++;
    return true;
  }
}

/** How many of the sorted values exceed `x`. */
function countOver(sorted: Float32Array, x: number): number {
  let n = 0;
  for (let k = sorted.length - 1; k >= 0 && (sorted[k] as number) > x; k--) n++;
  return n;
}

function medianOf(xs: Float32Array, scratch: Float32Array): number {
  const s = scratch;
  s.set(xs);
  s.sort();
  return s[s.length >> 1] as number;
}
