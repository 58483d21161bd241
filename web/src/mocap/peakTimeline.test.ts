/** Editing the peak timeline as a person does: add, drag, delete, accept proposals, undo. */
import { describe, expect, it } from 'vitest';
import {
  acceptProposals,
  addPair,
  deletePair,
  movePair,
  peakTimeline,
  redo,
  undo,
  warpKnots,
} from './peakTimeline';
import { SmoothWarp } from './warp';

const times = (t: ReturnType<typeof peakTimeline>): number[][] =>
  t.pairs.map((p) => [p.take_t, p.source_t]);

describe('peak timeline', () => {
  it('adds pins in take order and refuses a crossing one', () => {
    let t = peakTimeline();
    t = addPair(t, 2, 5).timeline;
    t = addPair(t, 1, 2).timeline;
    expect(times(t)).toEqual([
      [1, 2],
      [2, 5],
    ]);
    const crossing = addPair(t, 1.5, 6); // later than the pair at 2 s on the source clock
    expect(crossing.refused).toMatch(/cross/);
    expect(crossing.timeline).toBe(t);
  });

  it('makes a dragged pair a pin, and deleting and undo/redo work', () => {
    let t = peakTimeline([
      { take_t: 1, source_t: 2, pinned: false },
      { take_t: 2, source_t: 4, pinned: false },
    ]);
    t = movePair(t, 1, 2.2, 4.5).timeline;
    expect(t.pairs[1]).toEqual({ take_t: 2.2, source_t: 4.5, pinned: true });
    t = deletePair(t, 0).timeline;
    expect(times(t)).toEqual([[2.2, 4.5]]);
    t = undo(t);
    expect(times(t)).toEqual([
      [1, 2],
      [2.2, 4.5],
    ]);
    t = undo(undo(t));
    expect(times(t)).toEqual([
      [1, 2],
      [2, 4],
    ]);
    t = redo(t);
    expect(t.pairs[1]?.pinned).toBe(true);
    expect(movePair(t, 0, 3, 1).refused).toMatch(/cross/);
  });

  it('lets proposals fill in around the pins but never override one', () => {
    let t = peakTimeline([{ take_t: 2.5, source_t: 1.8, pinned: true }]);
    t = acceptProposals(
      t,
      [
        [1, 1],
        [2, 2],
        [3, 3],
      ],
      0.1,
    ).timeline;
    expect(t.pairs.map((p) => [p.take_t, p.source_t, p.pinned])).toEqual([
      [1, 1, false],
      [2.5, 1.8, true],
      [3, 3, false],
    ]);
  });

  it('gives knots a monotone warp goes through', () => {
    const t = peakTimeline([
      { take_t: 1.2, source_t: 2, pinned: true },
      { take_t: 9, source_t: 20, pinned: false }, // outside the ends: not a knot
    ]);
    const { takeT, sourceT } = warpKnots(t.pairs, 0.5, 3, 6);
    expect(takeT).toEqual([0.5, 1.2, 3]);
    expect(new SmoothWarp(takeT, sourceT).at(1.2)).toBeCloseTo(2, 12);
  });
});
