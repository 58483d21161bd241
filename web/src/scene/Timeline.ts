/**
 * The timeline strip: unreliable frames (reliability below RELIABLE_THRESHOLD, DESIGN.md
 * section 2 item 5) as red marks, twist keys as ticks, and the playhead; click or drag to scrub.
 * The marks are drawn once into an offscreen canvas, so a frame costs one drawImage and a line:
 * an hour-long session plays at display rate.
 */
import { RELIABLE_THRESHOLD } from '../mocap/reliability';

export class Timeline {
  private readonly ctx: CanvasRenderingContext2D | null;
  private readonly marks: HTMLCanvasElement;
  private time = 0;
  private keyTimes: number[] = [];
  private dragging = false;
  private readonly onDown = (e: PointerEvent) => {
    this.dragging = true;
    this.canvas.setPointerCapture(e.pointerId);
    this.scrub(e);
  };
  private readonly onMove = (e: PointerEvent) => {
    if (this.dragging) this.scrub(e);
  };
  private readonly onUp = (e: PointerEvent) => {
    this.dragging = false;
    if (this.canvas.hasPointerCapture(e.pointerId)) this.canvas.releasePointerCapture(e.pointerId);
  };

  constructor(
    readonly canvas: HTMLCanvasElement,
    private readonly t: Float64Array,
    reliability: Float32Array,
    private readonly onScrub: (timeS: number) => void,
  ) {
    this.ctx = canvas.getContext('2d');
    this.marks = document.createElement('canvas');
    this.renderMarks(reliability);
    canvas.addEventListener('pointerdown', this.onDown);
    canvas.addEventListener('pointermove', this.onMove);
    canvas.addEventListener('pointerup', this.onUp);
    canvas.addEventListener('pointercancel', this.onUp);
  }

  get duration(): number {
    const n = this.t.length;
    return n > 1 ? (this.t[n - 1] as number) - (this.t[0] as number) : 0;
  }

  /** Fraction of unreliable frames (shown beside the strip). */
  static unreliableFraction(reliability: Float32Array): number {
    let bad = 0;
    for (let i = 0; i < reliability.length; i++)
      if ((reliability[i] as number) < RELIABLE_THRESHOLD) bad++;
    return reliability.length ? bad / reliability.length : 0;
  }

  private renderMarks(reliability: Float32Array): void {
    const width = 1024;
    this.marks.width = width;
    this.marks.height = 1;
    const ctx = this.marks.getContext('2d');
    if (!ctx) return;
    const worst = worstPerColumn(this.t, reliability, width);
    const img = ctx.createImageData(width, 1);
    for (let x = 0; x < width; x++) {
      const bad = (worst[x] as number) < RELIABLE_THRESHOLD;
      img.data.set(bad ? [230, 60, 60, 255] : [60, 70, 90, 255], 4 * x);
    }
    ctx.putImageData(img, 0, 0);
  }

  setTime(timeS: number): void {
    this.time = timeS;
  }

  setKeys(times: number[]): void {
    this.keyTimes = times;
  }

  draw(): void {
    const ctx = this.ctx;
    if (!ctx) return;
    const w = this.canvas.clientWidth || this.canvas.width;
    const h = this.canvas.clientHeight || this.canvas.height;
    if (this.canvas.width !== w || this.canvas.height !== h) {
      this.canvas.width = w;
      this.canvas.height = h;
    }
    ctx.imageSmoothingEnabled = false;
    ctx.drawImage(this.marks, 0, 0, w, h);
    const d = this.duration || 1;
    ctx.fillStyle = '#2ec27e';
    for (const k of this.keyTimes) ctx.fillRect(Math.round((k / d) * w) - 1, 0, 3, h / 3);
    ctx.fillStyle = '#ffffff';
    ctx.fillRect(Math.round((this.time / d) * (w - 2)), 0, 2, h);
  }

  private scrub(e: PointerEvent): void {
    const rect = this.canvas.getBoundingClientRect();
    const f = Math.min(Math.max((e.clientX - rect.left) / rect.width, 0), 1);
    this.onScrub(f * this.duration);
  }

  dispose(): void {
    this.canvas.removeEventListener('pointerdown', this.onDown);
    this.canvas.removeEventListener('pointermove', this.onMove);
    this.canvas.removeEventListener('pointerup', this.onUp);
    this.canvas.removeEventListener('pointercancel', this.onUp);
  }
}

/**
 * The least reliable frame in each of `width` columns spanning the take's clock `t` (1 where a
 * column has no frame): what a reliability strip draws, shared by Timeline and ReviewTimeline.
 */
export function worstPerColumn(
  t: ArrayLike<number>,
  reliability: ArrayLike<number>,
  width: number,
): Float32Array {
  const n = reliability.length;
  const worst = new Float32Array(width).fill(1);
  const t0 = n ? (t[0] as number) : 0;
  const m = t.length;
  const d = (m > 1 ? (t[m - 1] as number) - (t[0] as number) : 0) || 1;
  for (let i = 0; i < n; i++) {
    const x = Math.min(width - 1, Math.floor((((t[i] as number) - t0) / d) * width));
    if ((reliability[i] as number) < (worst[x] as number)) worst[x] = reliability[i] as number;
  }
  return worst;
}
