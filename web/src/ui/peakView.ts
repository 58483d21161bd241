/**
 * The peak timeline's view (issue 14): which stretch of the take's clock the two tracks show
 * (zoom and pan, so markers closer than a 44 px target can be pulled apart and every one
 * reached), and where each clock lands in it. Both tracks share the take's axis; the clip's
 * clock is laid over the warp's span as a uniform stretch (its 0 at the span's start, its
 * duration at the span's end), as an NLA strip sits on the timeline, so pairs of a clip played
 * evenly over the span are drawn straight down.
 */

export interface View {
  t0: number; // s, the take's clock at the left edge
  t1: number; // s, ... at the right edge
}

export const MIN_VIEW_S = 0.25; // s, the most a view zooms in
export const ZOOM_STEP = 1.5; // a Zoom in / Zoom out button press, or a wheel notch

/** The whole take. */
export function fitView(takeFirstS: number, takeLastS: number): View {
  return { t0: takeFirstS, t1: Math.max(takeLastS, takeFirstS + MIN_VIEW_S) };
}

/** `view` moved by dtS, kept inside `full`. */
export function panBy(view: View, full: View, dtS: number): View {
  const w = view.t1 - view.t0;
  const t0 = Math.min(Math.max(view.t0 + dtS, full.t0), full.t1 - w);
  return { t0, t1: t0 + w };
}

/** Zoomed in by `factor` (> 1 in, < 1 out) about take time `atS`, which stays where it is. */
export function zoomAt(view: View, full: View, factor: number, atS: number): View {
  const w = view.t1 - view.t0;
  const fullW = full.t1 - full.t0;
  const nw = Math.min(Math.max(w / factor, Math.min(MIN_VIEW_S, fullW)), fullW);
  const f = w > 0 ? (atS - view.t0) / w : 0.5;
  const t0 = atS - f * nw;
  return panBy({ t0, t1: t0 + nw }, full, 0);
}

/** Where a clock's time lands in the view, 0–1 across (outside: off the track). */
export interface Axis {
  take(tS: number): number;
  clip(sourceS: number): number;
  takeAt(f: number): number; // the take time at fraction f across
  clipAt(f: number): number; // the clip time there
}

/** The axis of `view`, the clip's duration laid over the span [startS, endS] of the take. */
export function axisOf(
  view: View,
  span: { startS: number; endS: number; durationS: number },
): Axis {
  const w = view.t1 - view.t0 || 1;
  const pace = (span.endS - span.startS) / (span.durationS || 1); // take s per clip s
  return {
    take: (t) => (t - view.t0) / w,
    clip: (s) => (span.startS + s * pace - view.t0) / w,
    takeAt: (f) => view.t0 + f * w,
    clipAt: (f) => (view.t0 + f * w - span.startS) / (pace || 1),
  };
}

/**
 * Two fingers: the view in which the take times that were under them at fractions fromA, fromB
 * of `start` are now under toA, toB (pinch zooms, both moving together pans), kept inside `full`.
 */
export function pinchView(
  start: View,
  full: View,
  fromA: number,
  fromB: number,
  toA: number,
  toB: number,
): View {
  const w = start.t1 - start.t0;
  const tA = start.t0 + fromA * w;
  const tB = start.t0 + fromB * w;
  if (!(Math.abs(toB - toA) > 1e-3) || !(Math.abs(tB - tA) > 0)) return start;
  const fullW = full.t1 - full.t0;
  const nw = Math.min(Math.max((tB - tA) / (toB - toA), Math.min(MIN_VIEW_S, fullW)), fullW);
  const mid = (tA + tB) / 2;
  const t0 = mid - ((toA + toB) / 2) * nw;
  return panBy({ t0, t1: t0 + nw }, full, 0);
}
