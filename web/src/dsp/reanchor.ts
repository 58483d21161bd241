/**
 * Re-anchoring a cycle on the reference slot (Python twin: reanchor in
 * server/accmocap/decode/slots.py).
 *
 * DESIGN.md section 1: the inverse coupling integrates, so its constants are arbitrary. Cycle
 * i's data slots lie between the reference of cycle i - 1 and its own, so a line through those
 * two anchors it (exact for first order); a second-order inverse also leaves a slope and a
 * curvature, so then the parabola through the references of cycles i - 2, i - 1 and i. Causal,
 * like the batch decoder. A cycle with nothing before it cannot be anchored at all.
 */
import { REFERENCE_SLOT, SLOTS_PER_CYCLE } from './signal';

/** One cycle's unmixed slot levels and the centres (samples) of their windows. */
export interface AnchorRow {
  unmixed: Float64Array; // 16, full scale
  centers: Float64Array; // 16, samples
}

/**
 * Data slots minus the reference baseline into `out` (15 values, in slot order). `prev2` is
 * used only for second order (a parabola); without it the line stands in (re-locking).
 */
export function reanchor(
  cur: AnchorRow,
  prev: AnchorRow,
  prev2: AnchorRow | null,
  order: number,
  out: Float64Array,
): void {
  const ref = REFERENCE_SLOT;
  const rc = cur.unmixed[ref] as number;
  const tc = cur.centers[ref] as number;
  const rp = prev.unmixed[ref] as number;
  const tp = prev.centers[ref] as number;
  const parabola = order === 2 && prev2 !== null;
  const rq = parabola ? (prev2.unmixed[ref] as number) : 0;
  const tq = parabola ? (prev2.centers[ref] as number) : 0;
  let o = 0;
  for (let k = 0; k < SLOTS_PER_CYCLE; k++) {
    if (k === ref) continue;
    const t = cur.centers[k] as number;
    let base: number;
    if (parabola) {
      // Lagrange parabola through the three references
      const lq = ((t - tp) * (t - tc)) / ((tq - tp) * (tq - tc));
      const lp = ((t - tq) * (t - tc)) / ((tp - tq) * (tp - tc));
      const lc = ((t - tq) * (t - tp)) / ((tc - tq) * (tc - tp));
      base = rq * lq + rp * lp + rc * lc;
    } else {
      base = rp + ((rc - rp) * (t - tp)) / (tc - tp);
    }
    out[o++] = (cur.unmixed[k] as number) - base;
  }
}
