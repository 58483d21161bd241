/**
 * Cycles from sync edges, one edge at a time (Python twin: assemble_cycles and slot_bounds in
 * server/accmocap/decode/sync.py).
 *
 * DESIGN.md section 1: a cycle is a falling edge (slot 0), a rising edge (slot 8) and the next
 * falling edge. Each candidate triple is held to the median period of the PERIOD_HISTORY
 * candidates before it, so a cycle whose halves disagree with it (a dropped or repeated run of
 * samples, a glitch) is left out and no frame is ever made of shifted slots.
 */
import { SLOTS_PER_CYCLE } from './signal';
import { smallMedian } from './stats';
import { tuning } from './tuning';

/** Earlier candidate cycles whose median period a new cycle is held to. */
export const PERIOD_HISTORY = tuning('edges', 'period_history');
/** A cycle's period and halves may differ from the median by this fraction (or one sample). */
const PERIOD_TOLERANCE = tuning('edges', 'period_tolerance');

export interface CycleSink {
  /** Sample positions of the cycle's edges; swing: mean |step| of its three edges, full scale. */
  onCycle(fall: number, rise: number, nextFall: number, swingFs: number): void;
}

export class CycleAssembler {
  // the last three edges
  private readonly pos = new Float64Array(3);
  private readonly rising = new Uint8Array(3);
  private readonly step = new Float64Array(3);
  private edges = 0;
  // periods of the latest candidates (samples)
  private readonly history = new Float64Array(PERIOD_HISTORY);
  private readonly scratch = new Float64Array(PERIOD_HISTORY);
  private historyCount = 0;
  private historyHead = 0;
  /** The median period (samples) the latest candidate was held to. */
  referencePeriod: number;

  constructor(
    private readonly periodHint: number, // samples, stands in while there is no history
    private readonly sink: CycleSink,
  ) {
    this.referencePeriod = periodHint;
  }

  onEdge(pos: number, rising: boolean, step: number): void {
    const p = this.pos;
    const r = this.rising;
    const s = this.step;
    p[0] = p[1] as number;
    p[1] = p[2] as number;
    p[2] = pos;
    r[0] = r[1] as number;
    r[1] = r[2] as number;
    r[2] = rising ? 1 : 0;
    s[0] = s[1] as number;
    s[1] = s[2] as number;
    s[2] = step;
    if (this.edges < 3) this.edges++;
    if (this.edges < 3 || r[0] || !r[1] || r[2]) return;
    const f = p[0] as number;
    const ri = p[1] as number;
    const f2 = p[2] as number;
    const period = f2 - f;
    const ref =
      this.historyCount > 0
        ? smallMedian(this.history, this.historyCount, this.scratch)
        : this.periodHint;
    this.referencePeriod = ref;
    const tol = Math.max(1.0, PERIOD_TOLERANCE * ref);
    const ok =
      Math.abs(period - ref) < tol &&
      Math.abs(ri - f - 0.5 * ref) < tol &&
      Math.abs(f2 - ri - 0.5 * ref) < tol;
    // the history is a ring; its order does not matter to the median
    this.history[this.historyHead] = period;
    this.historyHead = (this.historyHead + 1) % PERIOD_HISTORY;
    if (this.historyCount < PERIOD_HISTORY) this.historyCount++;
    if (ok) {
      const swing =
        (Math.abs(s[0] as number) + Math.abs(s[1] as number) + Math.abs(s[2] as number)) / 3.0;
      this.sink.onCycle(f, ri, f2, swing);
    }
  }
}

/** The 17 slot boundaries of a cycle (samples): 0..7 spaced between the falling and the rising
 * edge, 8..15 between the rising and the next falling edge (the 555 may run unevenly). */
export function slotBounds(fall: number, rise: number, nextFall: number, out: Float64Array): void {
  const half = SLOTS_PER_CYCLE / 2;
  for (let i = 0; i <= half; i++) out[i] = fall + (rise - fall) * (i / half);
  for (let i = 1; i <= half; i++) out[half + i] = rise + (nextFall - rise) * (i / half);
}

/** Cycles as columns, for the analysis (which may allocate). */
export interface CycleTable {
  fall: Float64Array;
  rise: Float64Array;
  nextFall: Float64Array;
  swing: Float64Array;
  count: number;
}

/** Edges as columns, for the analysis. */
export interface EdgeTable {
  pos: Float64Array;
  rising: Uint8Array;
  step: Float64Array;
  count: number;
}

/** All cycles among `edges` (the analysis: no history, the hint is the median candidate). */
export function assembleCycles(edges: EdgeTable): CycleTable {
  const periods: number[] = [];
  for (let i = 0; i + 2 < edges.count; i++) {
    if (!edges.rising[i] && edges.rising[i + 1] && !edges.rising[i + 2]) {
      periods.push((edges.pos[i + 2] as number) - (edges.pos[i] as number));
    }
  }
  const fall: number[] = [];
  const rise: number[] = [];
  const next: number[] = [];
  const swing: number[] = [];
  if (periods.length > 0) {
    const sorted = Float64Array.from(periods).sort();
    const h = sorted.length >> 1;
    const hint =
      sorted.length % 2 === 1
        ? (sorted[h] as number)
        : ((sorted[h - 1] as number) + (sorted[h] as number)) / 2;
    const assembler = new CycleAssembler(hint, {
      onCycle(f, r, f2, s) {
        fall.push(f);
        rise.push(r);
        next.push(f2);
        swing.push(s);
      },
    });
    for (let i = 0; i < edges.count; i++) {
      assembler.onEdge(edges.pos[i] as number, edges.rising[i] === 1, edges.step[i] as number);
    }
  }
  return {
    fall: Float64Array.from(fall),
    rise: Float64Array.from(rise),
    nextFall: Float64Array.from(next),
    swing: Float64Array.from(swing),
    count: fall.length,
  };
}
