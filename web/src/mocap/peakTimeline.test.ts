/** Editing the peak timeline as a person does: add, drag, delete, accept proposals, undo. */
import { describe, expect, it } from 'vitest';
import {
  acceptProposals,
  addPair,
  adoptElsewhere,
  deletePair,
  movePair,
  peakTimeline,
  redo,
  setMethod,
  setSensorPairs,
  setSpan,
  TimelineShelf,
  undo,
  warpKnots,
  type PeakTimeline,
  type RetimeState,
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

describe('peak timeline: method, span and sensor pairs in the same history', () => {
  const two = [
    { take_t: 1, source_t: 2, pinned: false },
    { take_t: 5, source_t: 8, pinned: true },
  ];

  it('undoes a change of method like any other edit', () => {
    let t = peakTimeline(two);
    expect(setMethod(t, 'linear').timeline).toBe(t); // the same method: no step
    t = setMethod(t, 'smooth').timeline;
    t = addPair(t, 3, 5).timeline;
    t = setMethod(t, 'dtw').timeline;
    expect(t.method).toBe('dtw');
    t = undo(t);
    expect(t.method).toBe('smooth');
    expect(t.pairs).toHaveLength(3); // the pair added after 'smooth' stays
    t = undo(undo(t));
    expect(t.method).toBe('linear');
    expect(t.pairs).toHaveLength(2);
    t = redo(t);
    expect(t.method).toBe('smooth');
  });

  it('sets the span, removes the pairs it leaves out, and undo brings them back', () => {
    let t = peakTimeline(two);
    const r = setSpan(t, { startS: 2, endS: 7 });
    expect(r.dropped).toBe(1);
    t = r.timeline;
    expect(t.span).toEqual({ startS: 2, endS: 7 });
    expect(times(t)).toEqual([[5, 8]]);
    expect(setSpan(t, { startS: 3, endS: 3.1 }).refused).toMatch(/at least 0.2 s/);
    t = undo(t);
    expect(t.span).toBeNull();
    expect(times(t)).toEqual([
      [1, 2],
      [5, 8],
    ]);
  });

  it('refuses a pair dragged or added outside the span, and keeps the one inside', () => {
    const t = setSpan(peakTimeline(two), { startS: 2, endS: 7 }).timeline;
    const dragged = movePair(t, 0, 7.5, 9);
    expect(dragged.refused).toMatch(/inside the warp span/);
    expect(dragged.timeline).toBe(t);
    expect(addPair(t, 1.5, 1).refused).toMatch(/inside the warp span/);
    expect(times(movePair(t, 0, 6, 9).timeline)).toEqual([[6, 9]]);
  });

  it('chooses which sensor rides on which bone, once each, at least one', () => {
    let t = peakTimeline(two);
    t = setSensorPairs(t, [
      { bone: 'shin', sensor: 3 },
      { bone: 'thigh', sensor: 1 },
    ]).timeline;
    expect(t.sensorPairs.map((r) => r.sensor)).toEqual([1, 3]);
    expect(setSensorPairs(t, []).refused).toMatch(/at least one sensor/);
    expect(
      setSensorPairs(t, [
        { bone: 'shin', sensor: 3 },
        { bone: 'thigh', sensor: 3 },
      ]).refused,
    ).toMatch(/one bone only/);
    expect(undo(t).sensorPairs).toEqual([]);
  });
});

describe('peak timeline: a change saved elsewhere joins the history', () => {
  it('becomes one step: Undo goes back to what this tab showed, and the steps before it stay', () => {
    let t = peakTimeline([{ take_t: 1, source_t: 2, pinned: false }]);
    t = addPair(t, 3, 5).timeline; // this tab's edits
    t = setMethod(t, 'smooth').timeline;
    t = undo(t); // a redo step, which the change elsewhere drops (as any edit does)
    const mine = t;
    // another tab saved dtw with a pin moved (and its pairs in another order)
    const theirs = {
      pairs: [
        { take_t: 3.2, source_t: 5.1, pinned: true },
        { take_t: 1, source_t: 2, pinned: false },
      ],
      method: 'dtw' as const,
      span: null,
      sensorPairs: [],
    };
    t = adoptElsewhere(t, theirs);
    expect(t.method).toBe('dtw');
    expect(times(t)).toEqual([
      [1, 2],
      [3.2, 5.1],
    ]);
    expect(t.future).toHaveLength(0);
    expect(t.past).toHaveLength(mine.past.length + 1);
    t = undo(t); // this tab's own timeline again
    expect(t.method).toBe('linear');
    expect(times(t)).toEqual(times(mine));
    t = undo(t); // and its own earlier step
    expect(times(t)).toEqual([[1, 2]]);
    t = redo(redo(t)); // forward again to the other tab's
    expect(t.method).toBe('dtw');
    // the same state read again is no step
    expect(adoptElsewhere(t, theirs)).toBe(t);
  });
});

describe('peak timeline: each clip keeps its undo history while the page is open', () => {
  const saved = (t: PeakTimeline): RetimeState => ({
    pairs: t.pairs.map((p) => ({ ...p })), // as the document gives it back: equal, not the same
    method: t.method,
    span: t.span,
    sensorPairs: t.sensorPairs,
  });

  it('switch clips, come back: Undo goes on where it stopped', () => {
    const shelf = new TimelineShelf();
    // clip A: a pair deleted, the method changed
    let a = shelf.enter(
      'A',
      'take',
      saved(
        peakTimeline([
          { take_t: 1, source_t: 2, pinned: false },
          { take_t: 2, source_t: 4, pinned: false },
        ]),
      ),
    );
    expect(a.past).toHaveLength(0);
    a = deletePair(a, 0).timeline;
    a = setMethod(a, 'smooth').timeline;
    shelf.leave('A', 'take', a);
    // clip B: its own edits and history
    let b = shelf.enter(
      'B',
      'take',
      saved(peakTimeline([{ take_t: 5, source_t: 9, pinned: false }])),
    );
    b = addPair(b, 6, 11).timeline;
    shelf.leave('B', 'take', b);
    // back on A (the document holds what A showed): its history is there
    a = shelf.enter('A', 'take', saved(a));
    expect(a.past).toHaveLength(2);
    a = undo(a);
    expect(a.method).toBe('linear');
    a = undo(a);
    expect(times(a)).toEqual([
      [1, 2],
      [2, 4],
    ]);
    expect(a.past).toHaveLength(0);
    // and B's is its own
    b = shelf.enter('B', 'take', saved(b));
    expect(times(undo(b))).toEqual([[5, 9]]);
    // another take of the same clip has its own timeline
    expect(shelf.enter('A', 'other take', saved(peakTimeline())).past).toHaveLength(0);
  });

  it('a change saved elsewhere while the clip was not shown becomes one more step', () => {
    const shelf = new TimelineShelf();
    let a = shelf.enter(
      'A',
      'take',
      saved(peakTimeline([{ take_t: 1, source_t: 2, pinned: false }])),
    );
    a = addPair(a, 3, 5).timeline;
    shelf.leave('A', 'take', a);
    const theirs = { ...saved(a), method: 'dtw' as const };
    const back = shelf.enter('A', 'take', theirs);
    expect(back.method).toBe('dtw');
    expect(back.past).toHaveLength(2);
    expect(undo(back).method).toBe('linear');
    expect(times(undo(undo(back)))).toEqual([[1, 2]]);
  });
});
