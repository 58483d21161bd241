/**
 * Retiming in the session document (issue 14 items 2–3): the peak timeline's pairs and method
 * for one clip on one take (`retiming[]`), and the warp they make sampled into the clip's
 * `time_map` (take t → clip t), which playback (SessionPlayer through clipTime) and export
 * (server accmocap.clips.timemap) read. Also what the timeline compares: the bones that carry a
 * sensor and that a clip joint drives (`sensor_pairs`, default: every such bone).
 */
import type { TimedPair } from '../mocap/pairs';
import { mergePins, proposePairs } from '../mocap/pairs';
import type { Peaks } from '../mocap/peaks';
import { warpKnots, type RetimeState, type SensorRide, type TakeSpan } from '../mocap/peakTimeline';
import { inverseAt, sampleWarp, type SampledMap } from '../mocap/retimeCurves';
import type { WarpMethod } from '../mocap/warp';
import {
  POSITIONS,
  type Clip,
  type Position,
  type Retiming,
  type SessionDoc,
  type TimeMap,
} from './document';

export const PAIR_TOLERANCE_S = [0.3, 0.12] as const; // the two rounds (accmocap.retime)
export const PIN_GAP_S = 0.1;

export interface SensorBone {
  bone: string;
  boneIndex: number; // in the rig
  position: Position;
  sensor: number; // 0–4
}

/** Each bone with a sensor (sensor_assignment) that a clip joint drives: the default rides. */
export function defaultRides(doc: SessionDoc, clip: Clip): SensorRide[] {
  const driven = new Set(Object.values(clip.bone_map));
  return (doc.rig?.bones ?? []).flatMap(({ name }) => {
    const position = doc.sensor_assignment[name]?.position;
    return position && driven.has(name)
      ? [{ bone: name, sensor: POSITIONS.indexOf(position) }]
      : [];
  });
}

/** The bones compared: the chosen rides (the retiming's sensor_pairs), else the default ones. */
export function sensorBones(
  doc: SessionDoc,
  clip: Clip,
  rides: readonly SensorRide[] = [],
): SensorBone[] {
  const names = (doc.rig?.bones ?? []).map((b) => b.name);
  const chosen = rides.length ? rides : defaultRides(doc, clip);
  return chosen.flatMap(({ bone, sensor }) => {
    const boneIndex = names.indexOf(bone);
    const position = POSITIONS[sensor];
    return boneIndex >= 0 && position ? [{ bone, boneIndex, position, sensor }] : [];
  });
}

/** What the peak timeline edits, as the document holds it (old documents: defaults). */
export function retimeStateOf(r: Retiming): RetimeState {
  return {
    pairs: r.pairs,
    method: r.method,
    span: r.start_s != null && r.end_s != null ? { startS: r.start_s, endS: r.end_s } : null,
    sensorPairs: r.sensor_pairs.map(({ bone, position }) => ({
      bone,
      sensor: POSITIONS.indexOf(position),
    })),
  };
}

/** A timeline state as one string: equal states (from the document or the panel), equal keys. */
export function retimeKey(state: RetimeState): string {
  return JSON.stringify([
    state.pairs.map((p) => [p.take_t, p.source_t, p.pinned]),
    state.method,
    state.span ? [state.span.startS, state.span.endS] : null,
    state.sensorPairs.map((r) => [r.bone, r.sensor]),
  ]);
}

export function retimingOf(doc: SessionDoc, clipId: string, takeId: string): Retiming | null {
  return doc.retiming.find((r) => r.clip === clipId && r.take === takeId) ?? null;
}

/** The clip with a retiming on this take (the one the timeline opens with), or null. */
export function retimedClip(doc: SessionDoc, takeId: string | null): string | null {
  const r = doc.retiming.find((x) => x.take === takeId && doc.clips.some((c) => c.id === x.clip));
  return r?.clip ?? null;
}

export interface Span {
  startS: number; // take time of the clip's first frame (the span's start, else the take's first)
  endS: number; // ... of its last (the span's end, else the take's last)
  durationS: number; // the clip's
}

/** The warp's span: the chosen one, else the take's first and last frame. */
export function spanOf(
  chosen: TakeSpan | null,
  takeFirstS: number,
  takeLastS: number,
  durationS: number,
): Span {
  return chosen
    ? { startS: chosen.startS, endS: chosen.endS, durationS }
    : { startS: takeFirstS, endS: takeLastS, durationS };
}

/** The time map a warp through the pairs makes (dense dtw knots replace the pairs). */
export function timeMapOf(
  pairs: readonly TimedPair[],
  method: WarpMethod,
  span: Span,
  dtwKnots: { takeT: number[]; sourceT: number[] } | null = null,
): SampledMap {
  const knots =
    method === 'dtw' && dtwKnots
      ? dtwKnots
      : warpKnots(pairs, span.startS, span.endS, span.durationS);
  return sampleWarp(method === 'dtw' && !dtwKnots ? 'linear' : method, knots.takeT, knots.sourceT);
}

/**
 * A span the user chose is what the time map covers with dtw too: dtw looks for the clip inside
 * it and holds a still clip's first / last frame, so knots that start late or end early are
 * carried to the span's ends, and playback and export cover the span, as for linear and smooth.
 */
export function knotsOverSpan(
  knots: { takeT: number[]; sourceT: number[] },
  span: Span,
): { takeT: number[]; sourceT: number[] } {
  const takeT = [...knots.takeT];
  const sourceT = [...knots.sourceT];
  if (!(takeT[0] !== undefined && takeT[0] <= span.startS)) {
    takeT.unshift(span.startS);
    sourceT.unshift(0);
  }
  const last = takeT[takeT.length - 1] as number;
  if (last < span.endS) {
    takeT.push(span.endS);
    sourceT.push(span.durationS);
  }
  return { takeT, sourceT };
}

/** 53 bits of a string's hash (cyrb53), as 14 hex digits: a name for the inputs, not a secret. */
function hash53(text: string): string {
  let h1 = 0xdeadbeef;
  let h2 = 0x41c6ce57;
  for (let i = 0; i < text.length; i++) {
    const c = text.charCodeAt(i);
    h1 = Math.imul(h1 ^ c, 2654435761);
    h2 = Math.imul(h2 ^ c, 1597334677);
  }
  h1 = Math.imul(h1 ^ (h1 >>> 16), 2246822507) ^ Math.imul(h2 ^ (h2 >>> 13), 3266489909);
  h2 = Math.imul(h2 ^ (h2 >>> 16), 2246822507) ^ Math.imul(h1 ^ (h1 >>> 13), 3266489909);
  return (4294967296 * (2097151 & h2) + (h1 >>> 0)).toString(16).padStart(14, '0');
}

/** The parts of a retiming its warp is drawn from, `pairs` standing for its pairs. */
function inputsOf(doc: SessionDoc, clip: Clip, r: Retiming, pairs: unknown): string {
  const rides = retimeStateOf(r).sensorPairs;
  const bones = sensorBones(doc, clip, rides).map((b) => [b.bone, b.sensor]);
  return hash53(
    JSON.stringify([
      clip.id,
      r.take,
      clip.fps,
      clip.frames,
      r.method,
      pairs,
      r.start_s ?? null,
      r.end_s ?? null,
      bones,
      Object.entries(clip.bone_map).sort(([a], [b]) => (a < b ? -1 : a > b ? 1 : 0)),
    ]),
  );
}

/** The inputs hashed over every pair, pinned or not: what linear and smooth draw through, and a
 * map drawn through the pairs under dtw (its refusal's linear warp; and what a dtw map was
 * stored with before dtw started from its own pairs, so such a map stays fresh). */
export function pairsInputs(doc: SessionDoc, clip: Clip, r: Retiming): string {
  return inputsOf(
    doc,
    clip,
    r,
    r.pairs.map((p) => [p.take_t, p.source_t, p.pinned]),
  );
}

/**
 * What a retiming's warp is drawn from, hashed: the clip and take, the method, the pairs, the
 * span, the bones compared (the chosen rides, else the default ones, with their sensors) and
 * the clip joint that drives each bone. With dtw, of the pairs only the pins: dtw starts from
 * pairs it proposes itself around them (ui/retimeDtw.ts), so moving, adding or deleting an
 * unpinned pair does not change its warp and does not align again.
 * Stored next to the time map (TimeMap.inputs) when the map is drawn from them; a map whose
 * inputs are not its retiming's is stale, whatever its method says (timeMapFresh).
 */
export function warpInputs(doc: SessionDoc, clip: Clip, r: Retiming): string {
  if (r.method !== 'dtw') return pairsInputs(doc, clip, r);
  const pins = r.pairs.filter((p) => p.pinned).map((p) => [p.take_t, p.source_t]);
  return inputsOf(doc, clip, r, { pins });
}

/** A time map holds the warp of this retiming's present inputs (a dtw map also when it was
 * drawn through every pair, and none of them changed: pairsInputs). */
function mapFreshFor(doc: SessionDoc, clip: Clip, r: Retiming, tm: TimeMap): boolean {
  if (!tm.inputs || tm.take !== r.take) return false;
  if (tm.inputs === warpInputs(doc, clip, r)) return true;
  return r.method === 'dtw' && tm.inputs === pairsInputs(doc, clip, r);
}

/** The clip's time map is on this take and drawn from its retiming's present inputs. */
export function timeMapFresh(doc: SessionDoc, clipId: string, takeId: string): boolean {
  const clip = doc.clips.find((c) => c.id === clipId);
  const r = retimingOf(doc, clipId, takeId);
  const tm = clip?.time_map;
  return Boolean(clip && r && tm && tm.take === takeId && mapFreshFor(doc, clip, r, tm));
}

/** The retiming entry the document holds for a timeline state. */
function retimingEntry(clipId: string, takeId: string, state: RetimeState): Retiming {
  return {
    clip: clipId,
    take: takeId,
    pairs: state.pairs.map(({ take_t, source_t, pinned }) => ({ take_t, source_t, pinned })),
    method: state.method,
    sensor_pairs: state.sensorPairs.flatMap(({ bone, sensor }) => {
      const position = POSITIONS[sensor];
      return position ? [{ bone, position }] : [];
    }),
    start_s: state.span?.startS ?? null,
    end_s: state.span?.endS ?? null,
  };
}

/** The inputs hash a timeline state would have in this document (see warpInputs). */
export function stateInputs(
  doc: SessionDoc,
  clipId: string,
  takeId: string,
  state: RetimeState,
): string | null {
  const clip = doc.clips.find((c) => c.id === clipId);
  return clip ? warpInputs(doc, clip, retimingEntry(clipId, takeId, state)) : null;
}

/**
 * The document with this clip's retiming on this take (all the timeline edits) and its time map.
 * `drawn`: the map is the warp of these inputs (it is stored with their hash); false: it stands
 * in while dtw aligns (stored as `linear`, without inputs, so a reload or another tab sees it is
 * stale and aligns again).
 */
export function withRetiming(
  doc: SessionDoc,
  clipId: string,
  takeId: string,
  state: RetimeState,
  map: SampledMap,
  drawn = true,
): SessionDoc {
  const old = retimingOf(doc, clipId, takeId);
  const entry = retimingEntry(clipId, takeId, state);
  const clip = doc.clips.find((c) => c.id === clipId);
  const inputs = drawn && clip ? warpInputs(doc, clip, entry) : null;
  const retiming = [...doc.retiming.filter((r) => r !== old), entry];
  // a dtw edit its saved map is still the warp of (an unpinned pair moved, added or deleted):
  // the map stays, fresh, and dtw does not align again
  const tm = clip?.time_map;
  if (!drawn && clip && tm && mapFreshFor(doc, clip, entry, tm)) return { ...doc, retiming };
  return {
    ...doc,
    retiming,
    clips: doc.clips.map((c) =>
      c.id === clipId
        ? {
            ...c,
            time_map: {
              take: takeId,
              method: drawn ? state.method : 'linear',
              take_t: map.take_t,
              source_t: map.source_t,
              inputs,
            },
          }
        : c,
    ),
  };
}

/**
 * The document with a dtw warp that arrived for `inputs`, or null when the retiming changed
 * meanwhile (an edit here, or a document loaded from another tab): a stale result is never saved.
 * `throughPairs`: the map is drawn through the retiming's present pairs (dtw refused: the linear
 * warp), so it is stored with every pair hashed (pairsInputs) and goes stale when any changes.
 */
export function withDtwMap(
  doc: SessionDoc,
  clipId: string,
  takeId: string,
  inputs: string,
  map: SampledMap,
  throughPairs = false,
): SessionDoc | null {
  const clip = doc.clips.find((c) => c.id === clipId);
  const r = retimingOf(doc, clipId, takeId);
  if (!clip || !r || r.method !== 'dtw' || warpInputs(doc, clip, r) !== inputs) return null;
  const stored = throughPairs ? pairsInputs(doc, clip, r) : inputs;
  return {
    ...doc,
    clips: doc.clips.map((c) =>
      c.id === clipId
        ? {
            ...c,
            time_map: {
              take: takeId,
              method: 'dtw',
              take_t: map.take_t,
              source_t: map.source_t,
              inputs: stored,
            },
          }
        : c,
    ),
  };
}

/**
 * Pairs proposed for the two tracks' peaks: the clip's peaks put on the take's clock by the warp
 * through `pins` (the ends pinned to the span), paired in order (pairs.ts), then again under the
 * warp through those pairs, closer (accmocap.retime auto_pairs' two rounds).
 */
export function proposeFor(
  takePeaks: Pick<Peaks, 'tS' | 'prominence'>,
  clipPeaks: Pick<Peaks, 'tS' | 'prominence'>,
  span: Span,
  pins: readonly TimedPair[] = [],
): Array<[number, number]> {
  let guide: readonly TimedPair[] = pins;
  let out: Array<[number, number]> = [];
  for (const tol of PAIR_TOLERANCE_S) {
    const map = timeMapOf(guide, 'linear', span);
    const animT = clipPeaks.tS.map((s) => inverseAt(map, s));
    const idx = proposePairs(takePeaks.tS, takePeaks.prominence, animT, clipPeaks.prominence, tol);
    out = idx.map(([i, j]) => [takePeaks.tS[i] as number, clipPeaks.tS[j] as number]);
    guide = mergePins(
      out,
      pins.map((p): [number, number] => [p.take_t, p.source_t]),
      PIN_GAP_S,
    );
  }
  return out;
}
