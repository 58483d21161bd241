/**
 * The peak timeline's drawing (under the session's timeline): two tracks, the clip's (clip time,
 * top) and the take's (take time, bottom), each with its |a| − 1 curve drawn faintly and its
 * unpaired peaks as small ticks; the pairs as lines between the tracks (a pin solid, a proposal
 * dashed); the playhead on both clocks; the take outside the warp's span shaded. Both tracks
 * are drawn through the view's axis (ui/peakView.ts: zoom, pan, the clip laid over the span).
 * The markers themselves are buttons over the canvas (ui/PeakTimelinePanel.tsx), so that they
 * have roles, names and 44 px targets.
 */

export const TRACK_H = 48; // px, each track
export const GAP_H = 40; // px, between them: where the pairs are drawn
export const TRACKS_H = 2 * TRACK_H + GAP_H;

export interface TrackData {
  curve: Float64Array; // the curve's values
  t: ArrayLike<number>; // s, each value's time on the track's clock
  t0: number; // s, the clock's first time
  duration: number; // s, from t0 to its last
  peaks: readonly number[]; // s, detected peaks
}

/** Where a time lands across the drawing, 0–1 (ui/peakView.ts Axis). */
export interface TrackAxis {
  take(tS: number): number;
  clip(sourceS: number): number;
}

export interface DrawnPair {
  take_t: number;
  source_t: number;
  pinned: boolean;
}

const CLIP_COLOR = '#3fbf7f'; // the clip's rig colour (scene/Rig.ts CLIP_BONE_COLOR)
const TAKE_COLOR = '#4f7cff';
const PIN_COLOR = '#ff9f43';
const PROPOSAL_COLOR = '#9bb5ff';

function curvePath(
  ctx: CanvasRenderingContext2D,
  track: TrackData,
  toX: (t: number) => number,
  w: number,
  top: number,
  color: string,
): void {
  const { curve, t } = track;
  const n = curve.length;
  if (n < 2) return;
  let hi = 0;
  for (let i = 0; i < n; i++) hi = Math.max(hi, curve[i] as number);
  if (!(hi > 0)) return;
  // the highest value per pixel column, as a filled silhouette
  const col = new Float64Array(Math.max(1, Math.ceil(w))).fill(-Infinity);
  for (let i = 0; i < n; i++) {
    const x = Math.floor(toX(t[i] as number));
    if (x >= 0 && x < col.length) col[x] = Math.max(col[x] as number, curve[i] as number);
  }
  ctx.beginPath();
  ctx.moveTo(0, top + TRACK_H);
  for (let x = 0; x < col.length; x++) {
    const v = col[x] as number;
    if (v === -Infinity) continue;
    ctx.lineTo(x, top + TRACK_H - (TRACK_H - 6) * Math.max(0, v / hi));
  }
  ctx.lineTo(w, top + TRACK_H);
  ctx.closePath();
  ctx.globalAlpha = 0.18;
  ctx.fillStyle = color;
  ctx.fill();
  ctx.globalAlpha = 1;
}

export class PeakTracks {
  private readonly ctx: CanvasRenderingContext2D | null;

  constructor(readonly canvas: HTMLCanvasElement) {
    this.ctx = canvas.getContext('2d');
  }

  draw(
    clip: TrackData,
    take: TrackData,
    pairs: readonly DrawnPair[],
    selected: number | null,
    playhead: { take: number; source: number } | null,
    axis: TrackAxis,
    span: { startS: number; endS: number },
  ): void {
    const ctx = this.ctx;
    if (!ctx) return;
    const w = this.canvas.clientWidth || this.canvas.width;
    const h = TRACKS_H;
    if (this.canvas.width !== w || this.canvas.height !== h) {
      this.canvas.width = w;
      this.canvas.height = h;
    }
    const xClip = (s: number) => axis.clip(s) * w;
    const xTake = (t: number) => axis.take(t) * w;
    const takeTop = TRACK_H + GAP_H;
    ctx.clearRect(0, 0, w, h);
    ctx.fillStyle = 'rgba(127, 127, 127, 0.12)';
    // the clip's track only where the clip is; the take's whole, darker outside the span
    const c0 = Math.max(0, xClip(0));
    const c1 = Math.min(w, xClip(clip.duration));
    if (c1 > c0) ctx.fillRect(c0, 0, c1 - c0, TRACK_H);
    ctx.fillRect(0, takeTop, w, TRACK_H);
    ctx.fillStyle = 'rgba(0, 0, 0, 0.28)';
    const s0 = Math.min(w, Math.max(0, xTake(span.startS)));
    const s1 = Math.min(w, Math.max(0, xTake(span.endS)));
    if (s0 > 0) ctx.fillRect(0, takeTop, s0, TRACK_H);
    if (s1 < w) ctx.fillRect(s1, takeTop, w - s1, TRACK_H);
    curvePath(ctx, clip, xClip, w, 0, CLIP_COLOR);
    curvePath(ctx, take, xTake, w, takeTop, TAKE_COLOR);
    // detected peaks not in a pair: ticks at the track's far edge
    const pairedSource = new Set(pairs.map((p) => p.source_t));
    const pairedTake = new Set(pairs.map((p) => p.take_t));
    ctx.fillStyle = CLIP_COLOR;
    for (const s of clip.peaks) if (!pairedSource.has(s)) ctx.fillRect(xClip(s) - 1, 0, 2, 8);
    ctx.fillStyle = TAKE_COLOR;
    for (const t of take.peaks) {
      if (!pairedTake.has(t)) ctx.fillRect(xTake(t) - 1, takeTop + TRACK_H - 8, 2, 8);
    }
    pairs.forEach((p, i) => {
      ctx.beginPath();
      ctx.setLineDash(p.pinned ? [] : [5, 4]);
      ctx.lineWidth = i === selected ? 3 : 1.5;
      ctx.strokeStyle = p.pinned ? PIN_COLOR : PROPOSAL_COLOR;
      ctx.moveTo(xClip(p.source_t), TRACK_H);
      ctx.lineTo(xTake(p.take_t), takeTop);
      ctx.stroke();
    });
    ctx.setLineDash([]);
    if (playhead) {
      ctx.fillStyle = '#ffffff';
      ctx.fillRect(Math.round(xClip(playhead.source)), 0, 2, TRACK_H);
      ctx.fillRect(Math.round(xTake(playhead.take)), takeTop, 2, TRACK_H);
    }
  }
}
