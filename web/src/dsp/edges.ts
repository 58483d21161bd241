/**
 * Edges of the sync square wave, found one sample at a time (Python twin: find_edges in
 * server/accmocap/decode/sync.py).
 *
 * DESIGN.md section 1: AC coupling droops the square wave between edges, so an edge is a step of
 * the whole swing within a few samples, seen on a short difference rather than on a threshold.
 * A run of samples whose difference is above half the swing is one edge, at the run's first
 * maximum; of two edges closer than `minSep` the smaller goes (ringing or a glitch can split an
 * edge); the edge's position is the sub-sample 50 % crossing between the plateaus either side.
 * The batch twin decides the same over a whole buffer; here every decision waits only until no
 * later sample can change it, so the edges come out the same whatever the block sizes.
 */
import { tuning } from './tuning';

/** Half-width (samples) of the difference that sees an edge. */
export const EDGE_SPAN = tuning('edges', 'edge_span');
/** A step must be at least this fraction of the sync's full swing to count as an edge. */
export const EDGE_FRACTION = tuning('edges', 'edge_fraction');
/** Sync swing below which the signal counts as absent (full scale, about -46 dBFS). */
export const MIN_SWING_FS = tuning('edges', 'min_swing_fs');
/** Swing below which frames are flagged weak (full scale, about -30 dBFS). */
export const WEAK_SWING_FS = tuning('edges', 'weak_swing_fs');

const S = EDGE_SPAN;
const W = 3 * S + 2; // samples from the edge to the plateaus either side
const PENDING = 16; // decided edges waiting for their plateau samples

export interface EdgeSink {
  /** pos: samples from the first sample pushed (sub-sample); step: signed size, full scale. */
  onEdge(pos: number, rising: boolean, step: number): void;
}

export class EdgeDetector {
  private readonly ring: Float32Array; // the sync's latest samples
  private readonly mask: number;
  private readonly threshold: number; // full scale
  private n = 0; // samples pushed
  // the run of above-threshold differences in progress
  private inRun = false;
  private runStart = 0;
  private runPeak = 0;
  private runMax = 0;
  // the latest peak, whose fate the next peak may still change
  private havePeak = false;
  private peak = 0;
  private peakAd = 0;
  private peakKept = false;
  // decided peaks waiting for the samples after them
  private readonly pending = new Float64Array(PENDING);
  private pendingHead = 0;
  private pendingCount = 0;

  // the last settled peak (lowLatency: a later peak within minSep of it loses)
  private settled = -Infinity;
  private settledKept = false;

  /**
   * lowLatency: decide an edge as soon as its plateau samples are in (W + 1 samples after it)
   * instead of once no rival can come (minSep samples after it); a rival within minSep of a
   * decided edge is then dropped whatever its size. The batch decoder lets the larger of two
   * such peaks win, so the two differ only where two steps of the sync's size come closer than
   * 1/8 cycle (a glitch right at an edge).
   */
  constructor(
    swingFs: number,
    private readonly minSep: number, // samples
    private readonly sink: EdgeSink,
    private readonly lowLatency = false,
  ) {
    this.threshold = EDGE_FRACTION * swingFs;
    let size = 64;
    while (size < 4 * (minSep + 4 * W + 16)) size *= 2;
    this.ring = new Float32Array(size);
    this.mask = size - 1;
  }

  /** Samples pushed so far. */
  get samples(): number {
    return this.n;
  }

  push(value: number): void {
    const ring = this.ring;
    const mask = this.mask;
    ring[this.n & mask] = value;
    this.n++;
    const m = this.n - 1 - S; // the difference centred here is now known
    if (m >= S) {
      const d = Math.abs((ring[(m + S) & mask] as number) - (ring[(m - S) & mask] as number));
      if (d > this.threshold) {
        if (!this.inRun) {
          this.inRun = true;
          this.runStart = m;
          this.runPeak = m;
          this.runMax = d;
        } else if (d > this.runMax) {
          this.runPeak = m;
          this.runMax = d;
        }
      } else if (this.inRun) {
        this.inRun = false;
        this.onPeak(this.runPeak, this.runMax);
      }
      if (this.havePeak) {
        if (this.lowLatency) {
          if (this.n - 1 >= this.peak + W + 1) this.settlePeak();
        } else if (m >= this.peak + this.minSep) {
          // no later peak can come within minSep of it
          if (!this.inRun || this.runStart >= this.peak + this.minSep) this.settlePeak();
        }
      }
    }
    if (this.pendingCount > 0) this.emitReady(false);
  }

  /** The input ended: decide what is left (edges too close to the end are dropped). */
  flush(): void {
    if (this.inRun) {
      this.inRun = false;
      this.onPeak(this.runPeak, this.runMax);
    }
    if (this.havePeak) this.settlePeak();
    this.emitReady(true);
  }

  private onPeak(idx: number, ad: number): void {
    let kept = true;
    if (!this.havePeak && this.settledKept && idx - this.settled < this.minSep) {
      kept = false; // lowLatency: its rival was decided already
    }
    if (this.havePeak) {
      if (idx - this.peak < this.minSep && this.peakKept) {
        if (ad > this.peakAd) this.peakKept = false;
        else kept = false;
      }
      this.settlePeak();
    }
    this.havePeak = true;
    this.peak = idx;
    this.peakAd = ad;
    this.peakKept = kept;
  }

  private settlePeak(): void {
    this.havePeak = false;
    this.settled = this.peak;
    this.settledKept = this.peakKept;
    if (!this.peakKept || this.peak < W) return;
    if (this.pendingCount === PENDING) return; // cannot happen with edges minSep apart
    this.pending[(this.pendingHead + this.pendingCount) % PENDING] = this.peak;
    this.pendingCount++;
  }

  private emitReady(final: boolean): void {
    while (this.pendingCount > 0) {
      const idx = this.pending[this.pendingHead] as number;
      if (idx + W + 1 > this.n - 1) {
        if (!final) return;
        this.pendingCount = 0; // too close to the end to measure
        return;
      }
      this.pendingHead = (this.pendingHead + 1) % PENDING;
      this.pendingCount--;
      if (this.n - (idx - W) <= this.ring.length) this.measure(idx);
    }
  }

  /** The 50 % crossing between the plateaus at idx -/+ W. */
  private measure(idx: number): void {
    const ring = this.ring;
    const mask = this.mask;
    const lo = ring[(idx - W) & mask] as number;
    const hi = ring[(idx + W) & mask] as number;
    const mid = 0.5 * (lo + hi);
    const rising = hi > lo;
    const sgn = rising ? 1 : -1;
    let pos = idx;
    let prev = (ring[(idx - 2 * S) & mask] as number) - mid;
    for (let j = 0; j < 4 * S; j++) {
      const next = (ring[(idx - 2 * S + j + 1) & mask] as number) - mid;
      if (prev * sgn < 0 && !(next * sgn < 0)) {
        const frac = next !== prev ? -prev / (next - prev) : 0.5;
        pos = idx - 2 * S + j + frac;
        break;
      }
      prev = next;
    }
    this.sink.onEdge(pos, rising, hi - lo);
  }
}
