/** The peak timeline's zoom and pan: a person zooms on a crowd of markers and pans along. */
import { describe, expect, it } from 'vitest';
import { axisOf, fitView, MIN_VIEW_S, panBy, pinchView, zoomAt } from './peakView';

describe('peak timeline view', () => {
  const full = fitView(2, 12);

  it('zooms about the pointer, which stays put, and no further than MIN_VIEW_S', () => {
    const v = zoomAt(full, full, 4, 4.5);
    expect(v.t1 - v.t0).toBeCloseTo(2.5, 12);
    expect(axisOf(v, { startS: 2, endS: 12, durationS: 20 }).take(4.5)).toBeCloseTo(
      axisOf(full, { startS: 2, endS: 12, durationS: 20 }).take(4.5),
      12,
    );
    const deep = zoomAt(v, full, 1000, 4.5);
    expect(deep.t1 - deep.t0).toBeCloseTo(MIN_VIEW_S, 12);
    expect(zoomAt(v, full, 1 / 1000, 4.5)).toEqual(full); // zoomed out: the whole take
  });

  it('pans inside the take, never past its ends', () => {
    const v = zoomAt(full, full, 5, 7); // 2 s wide
    expect(panBy(v, full, -100)).toEqual({ t0: 2, t1: 4 });
    const right = panBy(v, full, 100);
    expect(right.t1).toBeCloseTo(12, 12);
    expect(right.t1 - right.t0).toBeCloseTo(2, 12);
  });

  it('lays the clip over the span: its 0 at the start, its duration at the end', () => {
    const a = axisOf(full, { startS: 4, endS: 9, durationS: 10 });
    expect(a.clip(0)).toBeCloseTo(a.take(4), 12);
    expect(a.clip(10)).toBeCloseTo(a.take(9), 12);
    expect(a.clipAt(a.clip(3.3))).toBeCloseTo(3.3, 12);
    expect(a.takeAt(a.take(7.7))).toBeCloseTo(7.7, 12);
  });

  it('follows two fingers: spread apart zooms in, keeping what was under them under them', () => {
    const v = pinchView(full, full, 0.4, 0.6, 0.2, 0.8); // 2 s now spread over 60 % of the width
    expect(v.t1 - v.t0).toBeCloseTo(2 / 0.6, 12);
    const a = axisOf(v, { startS: 2, endS: 12, durationS: 10 });
    expect(a.take(6)).toBeCloseTo(0.2, 12); // the take time under the first finger (0.4 of 2–12)
    expect(a.take(8)).toBeCloseTo(0.8, 12);
    expect(pinchView(full, full, 0.4, 0.6, 0.45, 0.55)).toEqual(full); // pinched in: no further out
  });
});
