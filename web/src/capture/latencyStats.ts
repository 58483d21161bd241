/**
 * How late live frames reach the page (the target: within one render quantum plus one
 * message after the cycle ends), over the last few hundred frame messages. Fixed-size: adding
 * never allocates.
 */

export interface LatencySummary {
  count: number; // messages measured in the window
  medianMs: number;
  p95Ms: number;
  maxMs: number;
}

export class LatencyStats {
  private readonly ring: Float64Array; // ms
  private readonly scratch: Float64Array;
  private next = 0;
  private filled = 0;

  constructor(capacity = 600) {
    this.ring = new Float64Array(capacity);
    this.scratch = new Float64Array(capacity);
  }

  add(ms: number): void {
    if (!Number.isFinite(ms)) return;
    this.ring[this.next] = ms;
    this.next = (this.next + 1) % this.ring.length;
    if (this.filled < this.ring.length) this.filled++;
  }

  summary(): LatencySummary | null {
    if (this.filled === 0) return null;
    const sorted = this.scratch.subarray(0, this.filled);
    sorted.set(this.ring.subarray(0, this.filled));
    sorted.sort();
    const at = (q: number) => sorted[Math.min(this.filled - 1, Math.floor(q * this.filled))] ?? NaN;
    return {
      count: this.filled,
      medianMs: at(0.5),
      p95Ms: at(0.95),
      maxMs: sorted[this.filled - 1] ?? NaN,
    };
  }

  clear(): void {
    this.next = 0;
    this.filled = 0;
  }
}
