import { describe, expect, it } from 'vitest';
import { FRAME_STRIDE, FRAME_T, FRAME_VALUES } from '../dsp/demux';
import { FrameWindow, VALUES_PER_FRAME } from './frameWindow';

/** `count` frames as the demultiplexer lays them out, frame k at t = k/60 with value v = k + v/100. */
function frames(from: number, count: number): Float64Array {
  const out = new Float64Array(count * FRAME_STRIDE);
  for (let f = 0; f < count; f++) {
    const k = from + f;
    out[f * FRAME_STRIDE + FRAME_T] = k / 60;
    for (let v = 0; v < VALUES_PER_FRAME; v++)
      out[f * FRAME_STRIDE + FRAME_VALUES + v] = k + v / 100;
  }
  return out;
}

describe('the live plot window', () => {
  it('holds 15 values per frame', () => {
    expect(FRAME_STRIDE - FRAME_VALUES).toBe(VALUES_PER_FRAME);
  });

  it('lays frames out oldest first, column by column', () => {
    const w = new FrameWindow(10);
    w.push(frames(0, 3), 3);
    const [t, s1x, , , , , , , , , , , , , , s5z] = w.columns();
    expect(Array.from(t ?? [])).toEqual([0, 1 / 60, 2 / 60]);
    expect(Array.from(s1x ?? [])).toEqual([0, 1, 2]);
    expect(Array.from(s5z ?? [])).toEqual([0 + 14 / 100, 1 + 14 / 100, 2 + 14 / 100]);
  });

  it('keeps only the newest frames once full, and counts all of them', () => {
    const w = new FrameWindow(4);
    w.push(frames(0, 3), 3);
    w.push(frames(3, 4), 4);
    expect(w.length).toBe(4);
    expect(w.total).toBe(7);
    expect(Array.from(w.columns()[1] ?? [])).toEqual([3, 4, 5, 6]);
    w.clear();
    expect(w.columns()[0]?.length).toBe(0);
  });
});
