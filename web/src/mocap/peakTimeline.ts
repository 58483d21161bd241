/**
 * The peak timeline's edits, pure (issue 14 item 2): pairs of an animation peak (source time)
 * and a take peak (take time). A pair a user adds or drags becomes a pin; proposals
 * (`acceptProposals`, from pairs.ts) fill in around the pins and never override one; an edit
 * that would make two pairs cross (or meet) on either clock is refused with a sentence; every
 * accepted edit can be undone and redone. The pairs are the session document's
 * `retiming[].pairs` ({take_t, source_t, pinned}); `warpKnots` gives what warp.ts draws.
 *
 * No Python twin: the server side reads the same pairs (accmocap.session, accmocap.retime).
 */
import { mergePins, type TimedPair } from './pairs';

export interface PeakTimeline {
  readonly pairs: readonly TimedPair[]; // sorted by take time, strictly increasing on both clocks
  readonly past: ReadonlyArray<readonly TimedPair[]>;
  readonly future: ReadonlyArray<readonly TimedPair[]>;
}

export interface EditResult {
  timeline: PeakTimeline;
  refused?: string; // why the edit was not made, for the person making it
}

const MAX_UNDO = 200;

export function peakTimeline(pairs: readonly TimedPair[] = []): PeakTimeline {
  return { pairs: [...pairs].sort((a, b) => a.take_t - b.take_t), past: [], future: [] };
}

/** Would `pairs` in take order fail to increase strictly on the source clock? */
function crossing(pairs: readonly TimedPair[]): boolean {
  for (let i = 1; i < pairs.length; i++) {
    const a = pairs[i - 1] as TimedPair;
    const b = pairs[i] as TimedPair;
    if (!(b.take_t > a.take_t && b.source_t > a.source_t)) return true;
  }
  return false;
}

function commit(t: PeakTimeline, pairs: TimedPair[]): EditResult {
  const sorted = pairs.sort((a, b) => a.take_t - b.take_t);
  if (crossing(sorted)) {
    return {
      timeline: t,
      refused:
        'that pair would cross another (both clocks must run forwards): move it past its neighbour first',
    };
  }
  return {
    timeline: { pairs: sorted, past: [...t.past, t.pairs].slice(-MAX_UNDO), future: [] },
  };
}

/** A new pinned pair (double-click / double-tap on both tracks). */
export function addPair(t: PeakTimeline, take_t: number, source_t: number): EditResult {
  return commit(t, [...t.pairs, { take_t, source_t, pinned: true }]);
}

/** Drag pair `index` to new times: it becomes a pin. */
export function movePair(
  t: PeakTimeline,
  index: number,
  take_t: number,
  source_t: number,
): EditResult {
  if (!t.pairs[index]) return { timeline: t, refused: 'no such pair' };
  const pairs = t.pairs.map((p, i) =>
    i === index ? { take_t, source_t, pinned: true } : { ...p },
  );
  return commit(t, pairs);
}

export function deletePair(t: PeakTimeline, index: number): EditResult {
  if (!t.pairs[index]) return { timeline: t, refused: 'no such pair' };
  return commit(
    t,
    t.pairs.filter((_, i) => i !== index).map((p) => ({ ...p })),
  );
}

/** Replace the unpinned pairs by new proposals; pins stay and win (pairs.ts mergePins). */
export function acceptProposals(
  t: PeakTimeline,
  proposed: ReadonlyArray<readonly [number, number]>,
  minGapS: number,
): EditResult {
  const pins = t.pairs.filter((p) => p.pinned).map((p): [number, number] => [p.take_t, p.source_t]);
  return commit(t, mergePins(proposed, pins, minGapS));
}

export function undo(t: PeakTimeline): PeakTimeline {
  const prev = t.past[t.past.length - 1];
  if (!prev) return t;
  return { pairs: prev, past: t.past.slice(0, -1), future: [t.pairs, ...t.future] };
}

export function redo(t: PeakTimeline): PeakTimeline {
  const next = t.future[0];
  if (!next) return t;
  return { pairs: next, past: [...t.past, t.pairs], future: t.future.slice(1) };
}

/** The warp's knots: the two pinned ends and the pairs strictly between them. */
export function warpKnots(
  pairs: readonly TimedPair[],
  startS: number,
  endS: number,
  durationS: number,
): { takeT: number[]; sourceT: number[] } {
  const inside = pairs.filter(
    (p) => p.take_t > startS && p.take_t < endS && p.source_t > 0 && p.source_t < durationS,
  );
  return {
    takeT: [startS, ...inside.map((p) => p.take_t), endS],
    sourceT: [0, ...inside.map((p) => p.source_t), durationS],
  };
}
