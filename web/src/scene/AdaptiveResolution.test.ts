import { describe, expect, it } from 'vitest';
import { AdaptiveResolution } from './AdaptiveResolution';

const VSYNC_MS = 1000 / 60;

/**
 * A rasteriser that spends `fullMs` at ratio 1 and scales with the pixels (ratio²), on a 60 Hz
 * display: a frame waits for the next vsync after the draw.
 */
function interval(ratio: number, fullMs: number): number {
  return VSYNC_MS * Math.max(1, Math.ceil((fullMs * ratio * ratio) / VSYNC_MS));
}

function run(a: AdaptiveResolution, fullMs: number, frames: number): number[] {
  const ratios: number[] = [];
  for (let k = 0; k < frames; k++) {
    a.frame(interval(a.ratio, fullMs));
    ratios.push(a.ratio);
  }
  return ratios;
}

describe('AdaptiveResolution', () => {
  it('lowers the pixel ratio while frames run late until they keep time, and settles there', () => {
    const a = new AdaptiveResolution({ maxRatio: 1 });
    // 40 ms a frame at full size (50 ms between frames): 1 → 0.58 (13.3 ms: on time), and
    // a step up to 0.72 (20.8 ms: late) goes back
    const ratios = run(a, 40, 3000);
    const settled = ratios.at(-1) as number;
    expect(settled).toBeGreaterThan(0.55);
    expect(settled).toBeLessThan(0.65);
    expect(interval(settled, 40)).toBeCloseTo(VSYNC_MS, 6);
    // a step up is tried now and then (the load may have changed), not every second
    expect(a.changes).toBeLessThanOrEqual(8);
    const late = ratios.filter((r) => interval(r, 40) > VSYNC_MS + 1).length;
    expect(late / ratios.length).toBeLessThan(0.1);
  });

  it('a step up that comes late goes straight back to the ratio that kept time', () => {
    const a = new AdaptiveResolution({ maxRatio: 1 });
    const ratios = run(a, 40, 6000).slice(500); // after settling
    expect(new Set(ratios).size).toBeLessThanOrEqual(2); // the settled ratio and one try above
    expect(Math.min(...ratios)).toBe(ratios[0]);
  });

  it('never goes below its floor, however slow the draw', () => {
    const a = new AdaptiveResolution({ maxRatio: 2, minRatio: 0.5 });
    const ratios = run(a, 1000, 2000);
    expect(Math.min(...ratios)).toBe(0.5);
    expect(ratios.at(-1)).toBe(0.5);
  });

  it('climbs back to the device ratio when the draw gets cheap again', () => {
    const a = new AdaptiveResolution({ maxRatio: 2 });
    run(a, 200, 1000);
    expect(a.ratio).toBeLessThan(1);
    run(a, 3, 4000); // 3 ms at ratio 1 (12 ms at 2): room for all of it
    expect(a.ratio).toBe(2);
  });

  it('steps down when the median keeps time but one frame in four stutters', () => {
    const a = new AdaptiveResolution({ maxRatio: 1 });
    // a draw just over the frame every fourth frame at ratio 1 (a heavier pose, a GC): 16.7 ms
    // median, 33 ms every fourth; a step down to 0.8 leaves room for it (0.64 of the pixels)
    let k = 0;
    for (let f = 0; f < 400; f++) {
      const heavy = k++ % 4 === 3;
      a.frame(heavy && a.ratio > 0.85 ? 2 * VSYNC_MS : VSYNC_MS);
    }
    expect(a.ratio).toBeCloseTo(0.8, 1);
    // and a step up to 1 that stutters again goes back: it never rests where it stutters
    for (let f = 0; f < 2000; f++) {
      const heavy = k++ % 4 === 3;
      a.frame(heavy && a.ratio > 0.85 ? 2 * VSYNC_MS : VSYNC_MS);
    }
    expect(a.ratio).toBeLessThan(0.85);
  });

  it('steps down from a ratio where one frame in ten stutters, and does not step back up', () => {
    // two late frames in every 20 above 0.85 (the p95 a vsync late), none below: it used to
    // rest there, a window with two stutters counted neither too slow nor on time
    const a = new AdaptiveResolution({ maxRatio: 1 });
    let late = 0;
    for (let f = 0; f < 3000; f++) {
      const stutter = a.ratio > 0.85 && (f % 20 === 3 || f % 20 === 13);
      if (stutter) late++;
      a.frame(stutter ? 2 * VSYNC_MS : VSYNC_MS);
    }
    expect(a.ratio).toBeLessThan(0.85);
    expect(late / 3000).toBeLessThan(0.02); // the tries above come back at once
  });

  it('a single stutter in a window does not change the ratio', () => {
    const a = new AdaptiveResolution({ maxRatio: 1 });
    for (let f = 0; f < 2000; f++) a.frame(f % 20 === 7 ? 2 * VSYNC_MS : VSYNC_MS);
    expect(a.ratio).toBe(1);
    expect(a.changes).toBe(0);
  });

  it('stays at full resolution when the frames keep time', () => {
    const a = new AdaptiveResolution({ maxRatio: 1 });
    run(a, 10, 2000);
    expect(a.ratio).toBe(1);
    expect(a.changes).toBe(0);
  });
});
