/**
 * Did the browser really give two distinct channels? (Issue 5, item 2.) Browsers that cannot
 * open a device in stereo, or a line-in set to mono, hand over one channel copied to both:
 * the board's two signals are then lost, and nothing downstream can recover them. Compare the
 * two channels over the first second; identical means mono.
 */

export type ChannelVerdict = 'unknown' | 'stereo' | 'mono';

export const MONO_MESSAGE =
  'this browser gave a mono input: pick the line-in and make sure it is set to stereo';

/** Below this, a sample difference is rounding, not signal (full-scale units). */
const SAME_SAMPLE_FS = 1e-6;
/** A channel quieter than this everywhere is silence, which says nothing about stereo. */
const SILENT_FS = 1e-5;

export class ChannelComparer {
  readonly windowSamples: number; // samples per channel compared before the verdict
  private seen = 0; // samples per channel compared so far
  private maxDifference = 0; // largest |left - right|, full scale
  private maxLevel = 0; // largest |left| or |right|, full scale
  private decided: ChannelVerdict = 'unknown';

  constructor(sampleRateHz: number, windowSeconds = 1) {
    this.windowSamples = Math.max(1, Math.round(sampleRateHz * windowSeconds));
  }

  /** Feed one block of both channels (any length); cheap enough for every render quantum. */
  add(left: Float32Array, right: Float32Array): void {
    if (this.decided !== 'unknown') return;
    const n = Math.min(left.length, right.length);
    for (let i = 0; i < n; i++) {
      const l = left[i] ?? 0;
      const r = right[i] ?? 0;
      const d = Math.abs(l - r);
      if (d > this.maxDifference) this.maxDifference = d;
      const a = Math.max(Math.abs(l), Math.abs(r));
      if (a > this.maxLevel) this.maxLevel = a;
    }
    this.seen += n;
    if (this.maxDifference > SAME_SAMPLE_FS) {
      this.decided = 'stereo'; // one different sample is proof enough
    } else if (this.seen >= this.windowSamples && this.maxLevel > SILENT_FS) {
      this.decided = 'mono';
    }
    // Silence on both channels: keep waiting, the board may not be plugged in yet.
  }

  get verdict(): ChannelVerdict {
    return this.decided;
  }
}
