/**
 * The peak timeline's edits, pure (issue 14 item 2): pairs of an animation peak (source time)
 * and a take peak (take time). A pair a user adds or drags becomes a pin; proposals
 * (`acceptProposals`, from pairs.ts) fill in around the pins and never override one; an edit
 * that would make two pairs cross (or meet) on either clock is refused with a sentence; every
 * accepted edit can be undone and redone, and so can a change of the warp method, of the warp's
 * span (its two ends on the take's clock) and of which sensor rides on which bone: one history
 * for everything the timeline edits. These are the session document's `retiming[]` (pairs
 * {take_t, source_t, pinned}, method, start_s/end_s, sensor_pairs); `warpKnots` gives what
 * warp.ts draws.
 *
 * No Python twin: the server side reads the same pairs (accmocap.session, accmocap.retime).
 */
import { mergePins, type TimedPair } from './pairs';
import type { WarpMethod } from './warp';

/** Where on the take's clock the clip's first and last frame land (an NLA strip's ends). */
export interface TakeSpan {
  readonly startS: number; // s, the take's clock
  readonly endS: number; // s, the take's clock
}

/** A sensor (0–4) riding on a bone (the session's, which a clip joint drives). */
export interface SensorRide {
  readonly bone: string;
  readonly sensor: number; // 0–4
}

/** What one undo step restores: everything the user edits on the peak timeline. */
export interface RetimeState {
  readonly pairs: readonly TimedPair[]; // sorted by take time, strictly increasing on both clocks
  readonly method: WarpMethod;
  readonly span: TakeSpan | null; // null: the take's first and last frame
  readonly sensorPairs: readonly SensorRide[]; // []: every bone with a sensor and a clip joint
}

export interface PeakTimeline extends RetimeState {
  readonly past: readonly RetimeState[];
  readonly future: readonly RetimeState[];
}

export interface EditResult {
  timeline: PeakTimeline;
  refused?: string; // why the edit was not made, for the person making it
  dropped?: number; // pairs an edit of the span left outside it (and removed)
}

const MAX_UNDO = 200;
export const MIN_SPAN_S = 0.2; // a warp span shorter than this is refused

export function peakTimeline(
  pairs: readonly TimedPair[] = [],
  rest: Partial<Omit<RetimeState, 'pairs'>> = {},
): PeakTimeline {
  return {
    pairs: [...pairs].sort((a, b) => a.take_t - b.take_t),
    method: rest.method ?? 'linear',
    span: rest.span ?? null,
    sensorPairs: rest.sensorPairs ?? [],
    past: [],
    future: [],
  };
}

const stateOf = ({ pairs, method, span, sensorPairs }: RetimeState): RetimeState => ({
  pairs,
  method,
  span,
  sensorPairs,
});

/** Would `pairs` in take order fail to increase strictly on the source clock? */
function crossing(pairs: readonly TimedPair[]): boolean {
  for (let i = 1; i < pairs.length; i++) {
    const a = pairs[i - 1] as TimedPair;
    const b = pairs[i] as TimedPair;
    if (!(b.take_t > a.take_t && b.source_t > a.source_t)) return true;
  }
  return false;
}

function commit(t: PeakTimeline, change: Partial<RetimeState>): EditResult {
  const pairs = change.pairs ? [...change.pairs].sort((a, b) => a.take_t - b.take_t) : t.pairs;
  if (change.pairs && crossing(pairs)) {
    return {
      timeline: t,
      refused:
        'that pair would cross another (both clocks must run forwards): move it past its neighbour first',
    };
  }
  const span = 'span' in change ? change.span : t.span;
  if (
    change.pairs &&
    span &&
    pairs.some((p) => !(p.take_t > span.startS && p.take_t < span.endS))
  ) {
    // the warp pins its ends to the span: a pair outside it could not count
    return {
      timeline: t,
      refused: 'a pair must lie inside the warp span: drag the span wider first',
    };
  }
  return {
    timeline: {
      ...stateOf(t),
      ...change,
      pairs,
      past: [...t.past, stateOf(t)].slice(-MAX_UNDO),
      future: [],
    },
  };
}

/** A new pinned pair (double-click / double-tap on both tracks). */
export function addPair(t: PeakTimeline, take_t: number, source_t: number): EditResult {
  return commit(t, { pairs: [...t.pairs, { take_t, source_t, pinned: true }] });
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
  return commit(t, { pairs });
}

export function deletePair(t: PeakTimeline, index: number): EditResult {
  if (!t.pairs[index]) return { timeline: t, refused: 'no such pair' };
  return commit(t, { pairs: t.pairs.filter((_, i) => i !== index).map((p) => ({ ...p })) });
}

/** Replace the unpinned pairs by new proposals; pins stay and win (pairs.ts mergePins). */
export function acceptProposals(
  t: PeakTimeline,
  proposed: ReadonlyArray<readonly [number, number]>,
  minGapS: number,
): EditResult {
  const pins = t.pairs.filter((p) => p.pinned).map((p): [number, number] => [p.take_t, p.source_t]);
  return commit(t, { pairs: mergePins(proposed, pins, minGapS) });
}

/** The warp method, as one undoable step (a choice of the same method changes nothing). */
export function setMethod(t: PeakTimeline, method: WarpMethod): EditResult {
  return method === t.method ? { timeline: t } : commit(t, { method });
}

/**
 * The warp span (null: the whole take). Pairs left outside it are removed in the same step (a
 * warp pins its ends to the span, so they could not count); Undo brings them back.
 */
export function setSpan(t: PeakTimeline, span: TakeSpan | null): EditResult {
  if (span && !(span.endS - span.startS >= MIN_SPAN_S)) {
    return {
      timeline: t,
      refused: `the warp span must be at least ${MIN_SPAN_S} s long: drag its ends apart`,
    };
  }
  if (
    span === t.span ||
    (span && t.span && span.startS === t.span.startS && span.endS === t.span.endS)
  ) {
    return { timeline: t };
  }
  const pairs = span
    ? t.pairs.filter((p) => p.take_t > span.startS && p.take_t < span.endS)
    : t.pairs;
  const r = commit(t, { span, pairs });
  return { ...r, dropped: t.pairs.length - pairs.length };
}

/** Which sensor rides on which bone (each sensor once); at least one, or nothing is compared. */
export function setSensorPairs(t: PeakTimeline, rides: readonly SensorRide[]): EditResult {
  if (rides.length === 0) {
    return {
      timeline: t,
      refused:
        'at least one sensor must ride on a clip joint for the curves to be compared: choose a joint for one',
    };
  }
  if (new Set(rides.map((r) => r.sensor)).size !== rides.length) {
    return { timeline: t, refused: 'a sensor can ride on one bone only' };
  }
  return commit(t, { sensorPairs: [...rides].sort((a, b) => a.sensor - b.sensor) });
}

export function undo(t: PeakTimeline): PeakTimeline {
  const prev = t.past[t.past.length - 1];
  if (!prev) return t;
  return { ...prev, past: t.past.slice(0, -1), future: [stateOf(t), ...t.future] };
}

export function redo(t: PeakTimeline): PeakTimeline {
  const next = t.future[0];
  if (!next) return t;
  return { ...next, past: [...t.past, stateOf(t)], future: t.future.slice(1) };
}

/**
 * The timeline after its retiming was changed elsewhere (another tab saved another one, and the
 * document was read again): that state becomes the current one as one more step of the same
 * history, so Undo goes back to what this timeline showed and the steps before it stay
 * (Blender and Maya keep one undo history per open document, whatever else saved it); Redo's
 * steps are dropped, as after any edit. The same state: the timeline unchanged.
 */
export function adoptElsewhere(t: PeakTimeline, state: RetimeState): PeakTimeline {
  const next = peakTimeline(state.pairs, state);
  const key = (x: RetimeState) =>
    JSON.stringify([
      x.pairs.map((p) => [p.take_t, p.source_t, p.pinned]),
      x.method,
      x.span ? [x.span.startS, x.span.endS] : null,
      x.sensorPairs.map((r) => [r.bone, r.sensor]),
    ]);
  if (key(next) === key(t)) return t;
  return { ...next, past: [...t.past, stateOf(t)].slice(-MAX_UNDO), future: [] };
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

/**
 * Each clip's timeline on each take, its undo history with it, kept while the page is open:
 * switching to another clip and back gives the timeline back as it was left (Undo goes on
 * where it stopped), as an editor keeps one history per open document. `leave` keeps the
 * timeline shown; `enter` gives the one kept, brought to the saved state (adoptElsewhere: a
 * change saved meanwhile, elsewhere, becomes one more step), or a fresh one without history.
 */
export class TimelineShelf {
  private readonly kept = new Map<string, PeakTimeline>();

  private static key(clip: string, take: string): string {
    return JSON.stringify([clip, take]);
  }

  leave(clip: string, take: string, t: PeakTimeline): void {
    this.kept.set(TimelineShelf.key(clip, take), t);
  }

  enter(clip: string, take: string, saved: RetimeState): PeakTimeline {
    const t = this.kept.get(TimelineShelf.key(clip, take));
    return t ? adoptElsewhere(t, saved) : peakTimeline(saved.pairs, saved);
  }
}
