/**
 * The last few seconds of live frames, column by column, for the plot (issue 5, item 3).
 * A ring of fixed capacity: pushing never allocates; `columns()` lays the ring out oldest
 * first into arrays made once, which is what uPlot draws.
 */
import { FRAME_STRIDE, FRAME_T, FRAME_VALUES } from '../dsp/demux';
import { DATA_SLOTS } from '../dsp/signal';

export const VALUES_PER_FRAME = DATA_SLOTS; // 5 sensors x 3 axes (shared/signal.json)

export class FrameWindow {
  readonly capacity: number; // frames kept
  private readonly ring: Float64Array; // capacity * FRAME_STRIDE
  private next = 0; // ring slot the next frame goes to
  private filled = 0; // frames held
  total = 0; // frames pushed since creation
  private readonly t: Float64Array; // laid-out columns, reused by every columns() call
  private readonly values: Float64Array[];

  constructor(capacity: number) {
    this.capacity = capacity;
    this.ring = new Float64Array(capacity * FRAME_STRIDE);
    this.t = new Float64Array(capacity);
    this.values = Array.from({ length: VALUES_PER_FRAME }, () => new Float64Array(capacity));
  }

  push(frames: Float64Array, count: number): void {
    for (let f = 0; f < count; f++) {
      this.ring.set(
        frames.subarray(f * FRAME_STRIDE, (f + 1) * FRAME_STRIDE),
        this.next * FRAME_STRIDE,
      );
      this.next = (this.next + 1) % this.capacity;
      if (this.filled < this.capacity) this.filled++;
    }
    this.total += count;
  }

  get length(): number {
    return this.filled;
  }

  /** [t_s, value 0..14], oldest first; views into arrays this window owns. */
  columns(): Float64Array[] {
    const start = (this.next - this.filled + this.capacity) % this.capacity;
    for (let i = 0; i < this.filled; i++) {
      const base = ((start + i) % this.capacity) * FRAME_STRIDE;
      this.t[i] = this.ring[base + FRAME_T] ?? 0;
      for (let v = 0; v < VALUES_PER_FRAME; v++) {
        (this.values[v] as Float64Array)[i] = this.ring[base + FRAME_VALUES + v] ?? 0;
      }
    }
    return [this.t.subarray(0, this.filled), ...this.values.map((c) => c.subarray(0, this.filled))];
  }

  clear(): void {
    this.next = 0;
    this.filled = 0;
    this.total = 0;
  }
}
