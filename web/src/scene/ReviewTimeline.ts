/**
 * The review page's timeline, touch first: a tall strip to scrub (tap or drag anywhere on it),
 * above it a band to loop a range (drag across it; a tap there clears the loop). Drawn on it:
 * unreliable frames (red), comments (yellow pins), peaks if the session has them (white ticks),
 * the loop range, what is not loaded yet (dimmed) and the playhead. The reliability and the
 * marks are drawn once into offscreen strips, and the canvas is drawn again only when something
 * on it changes (marks, loop, loaded, size); the playhead is an element of its own beside the
 * canvas, moved with a transform when it moves by a pixel: in play a frame costs nothing here.
 */
import { RELIABLE_THRESHOLD } from '../mocap/reliability';
import { worstPerColumn } from './Timeline';

/** Height of the loop band at the top, as a fraction of the canvas height. */
export const LOOP_BAND = 0.36;
const STRIP = 2048;

export interface LoopRange {
  a: number; // s from the take's first frame
  b: number;
}

export class ReviewTimeline {
  private readonly ctx: CanvasRenderingContext2D | null;
  private readonly reliabilityStrip: HTMLCanvasElement;
  private readonly markStrip: HTMLCanvasElement;
  /** The playhead: a positioned element over the canvas (review.css .review__playhead). */
  readonly playhead: HTMLDivElement;
  private readonly resizer: ResizeObserver | null = null;
  private time = 0;
  private loopRange: LoopRange | null = null;
  private loadedS = Infinity;
  private dirty = true;
  private headX = NaN;
  /** Times the canvas itself was drawn (not the playhead), for tests and the benchmark. */
  baseDraws = 0;
  private mode: 'scrub' | 'loop' | null = null;
  private anchor = 0;
  private startX = 0;
  /** The user scrubbed to a time, s. */
  onScrub: ((timeS: number) => void) | null = null;
  /** The user set (or cleared: null) the loop range. */
  onLoop: ((range: LoopRange | null) => void) | null = null;

  private readonly onDown = (e: PointerEvent) => this.down(e);
  private readonly onMove = (e: PointerEvent) => this.move(e);
  private readonly onUp = (e: PointerEvent) => this.up(e);

  constructor(
    readonly canvas: HTMLCanvasElement,
    private readonly t: Float64Array,
    reliability: Float32Array,
  ) {
    this.ctx = canvas.getContext('2d');
    this.reliabilityStrip = document.createElement('canvas');
    this.markStrip = document.createElement('canvas');
    this.renderReliability(reliability);
    this.setMarks([], []);
    this.playhead = document.createElement('div');
    this.playhead.className = 'review__playhead';
    this.playhead.setAttribute('aria-hidden', 'true');
    canvas.after(this.playhead);
    if (typeof ResizeObserver !== 'undefined') {
      this.resizer = new ResizeObserver(() => {
        this.dirty = true;
      });
      this.resizer.observe(canvas);
    }
    canvas.addEventListener('pointerdown', this.onDown);
    canvas.addEventListener('pointermove', this.onMove);
    canvas.addEventListener('pointerup', this.onUp);
    canvas.addEventListener('pointercancel', this.onUp);
  }

  get duration(): number {
    const n = this.t.length;
    return n > 1 ? (this.t[n - 1] as number) - (this.t[0] as number) : 0;
  }

  get loop(): LoopRange | null {
    return this.loopRange;
  }

  set loop(range: LoopRange | null) {
    this.loopRange = range;
    this.dirty = true;
  }

  /** Frames are in up to this time (s from the first frame); after it the strip is dimmed. */
  setLoaded(timeS: number, reliability?: Float32Array): void {
    this.loadedS = timeS;
    if (reliability) this.renderReliability(reliability);
    this.dirty = true;
  }

  private renderReliability(reliability: Float32Array): void {
    this.reliabilityStrip.width = STRIP;
    this.reliabilityStrip.height = 1;
    const ctx = this.reliabilityStrip.getContext('2d');
    if (!ctx) return;
    const worst = worstPerColumn(this.t, reliability, STRIP);
    const img = ctx.createImageData(STRIP, 1);
    for (let x = 0; x < STRIP; x++) {
      const bad = (worst[x] as number) < RELIABLE_THRESHOLD;
      img.data.set(bad ? [229, 72, 77, 255] : [58, 66, 82, 255], 4 * x);
    }
    ctx.putImageData(img, 0, 0);
  }

  /** Comment times and peak times (s from the take's first frame), drawn once into a strip. */
  setMarks(commentTimes: readonly number[], peakTimes: readonly number[]): void {
    const s = this.markStrip;
    s.width = STRIP;
    s.height = 2;
    const ctx = s.getContext('2d');
    if (!ctx) return;
    ctx.clearRect(0, 0, STRIP, 2);
    const d = this.duration || 1;
    ctx.fillStyle = '#ffffff';
    for (const p of peakTimes) ctx.fillRect(Math.round((p / d) * (STRIP - 3)), 1, 2, 1);
    ctx.fillStyle = '#ffd43b';
    for (const c of commentTimes) ctx.fillRect(Math.round((c / d) * (STRIP - 5)), 0, 5, 1);
    this.dirty = true;
  }

  setTime(timeS: number): void {
    this.time = timeS;
  }

  /** The canvas x (CSS px) of a time, for tests and hints. */
  xOf(timeS: number): number {
    const w = this.canvas.clientWidth || this.canvas.width;
    return (timeS / (this.duration || 1)) * w;
  }

  /** The playhead moved (cheap), and the canvas again if anything on it changed. */
  draw(): void {
    const cw = this.canvas.clientWidth || this.canvas.width;
    if (this.dirty) this.drawBase();
    const x = Math.round((this.time / (this.duration || 1)) * (cw - 3));
    if (x !== this.headX) {
      this.headX = x;
      this.playhead.style.transform = `translateX(${x}px)`;
    }
  }

  private drawBase(): void {
    this.dirty = false;
    const ctx = this.ctx;
    if (!ctx) return;
    this.baseDraws++;
    const dpr = Math.min(window.devicePixelRatio || 1, 2);
    const cw = this.canvas.clientWidth || this.canvas.width;
    const ch = this.canvas.clientHeight || this.canvas.height;
    const w = Math.round(cw * dpr);
    const h = Math.round(ch * dpr);
    if (this.canvas.width !== w || this.canvas.height !== h) {
      this.canvas.width = w;
      this.canvas.height = h;
    }
    const band = Math.round(h * LOOP_BAND);
    const d = this.duration || 1;
    const loop = this.loopRange;
    ctx.imageSmoothingEnabled = false;
    ctx.clearRect(0, 0, w, h);
    // the loop band
    ctx.fillStyle = 'rgba(255,255,255,0.06)';
    ctx.fillRect(0, 0, w, band - 2 * dpr);
    if (loop) {
      const xa = (loop.a / d) * w;
      const xb = (loop.b / d) * w;
      ctx.fillStyle = 'rgba(110,161,255,0.85)';
      ctx.fillRect(xa, 0, Math.max(xb - xa, 2), band - 2 * dpr);
    }
    // reliability strip, then comments (upper half) and peaks (lower half) over it
    const top = band;
    const sh = h - band;
    ctx.globalAlpha = 0.95;
    ctx.drawImage(this.reliabilityStrip, 0, top, w, sh);
    ctx.globalAlpha = 1;
    ctx.drawImage(this.markStrip, 0, 0, STRIP, 1, 0, top, w, sh * 0.45);
    ctx.drawImage(this.markStrip, 0, 1, STRIP, 1, 0, top + sh * 0.7, w, sh * 0.3);
    if (loop) {
      ctx.fillStyle = 'rgba(110,161,255,0.22)';
      ctx.fillRect((loop.a / d) * w, top, ((loop.b - loop.a) / d) * w, sh);
    }
    // not loaded yet: dimmed, with a thin line where the frames end
    if (this.loadedS < d) {
      const xl = Math.round((this.loadedS / d) * w);
      ctx.fillStyle = 'rgba(16,19,24,0.72)';
      ctx.fillRect(xl, top, w - xl, sh);
      ctx.fillStyle = 'rgba(255,255,255,0.5)';
      ctx.fillRect(xl, top, dpr, sh);
    }
    // the playhead element spans the strip, its knob on the band's edge
    const p = this.playhead.style;
    p.left = `${this.canvas.offsetLeft}px`;
    p.top = `${this.canvas.offsetTop + ch * LOOP_BAND - 3}px`;
    p.height = `${ch * (1 - LOOP_BAND) + 3}px`;
  }

  private timeAt(e: PointerEvent): number {
    const rect = this.canvas.getBoundingClientRect();
    const f = Math.min(Math.max((e.clientX - rect.left) / (rect.width || 1), 0), 1);
    return f * this.duration;
  }

  private down(e: PointerEvent): void {
    const rect = this.canvas.getBoundingClientRect();
    const inBand = e.clientY - rect.top < rect.height * LOOP_BAND;
    this.mode = inBand ? 'loop' : 'scrub';
    this.canvas.setPointerCapture?.(e.pointerId);
    this.anchor = this.timeAt(e);
    this.startX = e.clientX;
    if (this.mode === 'scrub') this.onScrub?.(this.anchor);
  }

  private move(e: PointerEvent): void {
    if (this.mode === 'scrub') this.onScrub?.(this.timeAt(e));
    else if (this.mode === 'loop' && Math.abs(e.clientX - this.startX) > 8) {
      const t = this.timeAt(e);
      this.loop = { a: Math.min(this.anchor, t), b: Math.max(this.anchor, t) };
      this.onLoop?.(this.loop);
    }
  }

  private up(e: PointerEvent): void {
    if (this.mode === 'loop' && Math.abs(e.clientX - this.startX) <= 8) {
      this.loop = null; // a tap on the band clears the loop
      this.onLoop?.(null);
    }
    this.mode = null;
    if (this.canvas.hasPointerCapture?.(e.pointerId))
      this.canvas.releasePointerCapture(e.pointerId);
  }

  dispose(): void {
    this.resizer?.disconnect();
    this.playhead.remove();
    this.canvas.removeEventListener('pointerdown', this.onDown);
    this.canvas.removeEventListener('pointermove', this.onMove);
    this.canvas.removeEventListener('pointerup', this.onUp);
    this.canvas.removeEventListener('pointercancel', this.onUp);
  }
}
