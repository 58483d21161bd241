/**
 * The peak timeline (issue 14 item 2), under the session's timeline: retime an imported clip to
 * the take by pairs of acceleration peaks. Two tracks, the clip's peaks (clip time) and the
 * take's (take time), their curves drawn faintly behind (scene/PeakTracks.ts); the pairs' ends
 * are markers (buttons: role and name, 44 px targets) that can be dragged (the pair becomes a
 * pin), added by double-click or double-tap on a track and deleted (select it, then Delete or
 * the Delete pair button); pairs are proposed automatically and a pin overrides a proposal; a
 * pair that would cross another is refused with a sentence; Undo (Ctrl/Cmd+Z) and Redo. Also:
 * the warp's span, two handles under the take track (where the clip's first and last frame land
 * on the take, like an NLA strip's ends; drag, or arrow keys); zoom and pan (wheel or pinch,
 * drag an empty track, Zoom in / Zoom out / Fit), so markers closer than a target can be pulled
 * apart; the warp method; and which sensor rides on which clip joint. Every one of those edits is
 * a step of the same undo history and saved in the document (retiming + the clip's time map,
 * autosave with If-Match); the clip plays beside the take on the take's clock through that map.
 * With dtw, an edit is saved at once (a linear map through the pairs standing in) and the dtw's
 * map when it arrives from the page's one worker; a map is stored with a hash of the inputs it
 * was drawn from, so a dtw map the document holds stale (a reload, another tab) is aligned
 * again; and with no span chosen the handles show the span dtw found ("found by dtw").
 *
 * Markers come in pairs only: a marker is a peak on one clock matched to a peak on the other, and
 * a lone one would say nothing to the warp; a double-click on one track places the other end at
 * the warp's guess (snapped to a free peak close by), so "place here, pair later" is one drag.
 *
 * The maths is pure and tested elsewhere: mocap/peakTimeline.ts (edits, undo), pairs.ts,
 * peaks.ts, retimeCurves.ts, warp.ts; session/retiming.ts (the document).
 */
import { useCallback, useEffect, useMemo, useRef, useState } from 'react';
import type { KeyboardEvent as ReactKeyboardEvent, PointerEvent as ReactPointerEvent } from 'react';
import type { components } from '../api/schema';
import { clipBoneQuats } from '../mocap/clipPose';
import { mergePins, type TimedPair } from '../mocap/pairs';
import { findCurvePeaks, type Peaks } from '../mocap/peaks';
import {
  acceptProposals,
  addPair,
  adoptElsewhere,
  deletePair,
  MIN_SPAN_S,
  movePair,
  peakTimeline,
  redo,
  setMethod,
  setSensorPairs,
  setSpan,
  TimelineShelf,
  undo,
  type EditResult,
  type PeakTimeline,
  type SensorRide,
  type TakeSpan,
} from '../mocap/peakTimeline';
import {
  inverseAt,
  pointsCurveG,
  sensorBoneRotations,
  sensorPoints,
  takeCurveG,
  warpAt,
} from '../mocap/retimeCurves';
import { frameRateHz } from '../mocap/smoothing';
import type { WarpMethod } from '../mocap/warp';
import { PeakTracks, TRACKS_H, type TrackData } from '../scene/PeakTracks';
import type { RigSpec } from '../scene/Rig';
import type { SessionDoc } from '../session/document';
import type { Frames } from '../session/framesBinary';
import {
  defaultRides,
  knotsOverSpan,
  PIN_GAP_S,
  proposeFor,
  retimedClip,
  retimeKey,
  retimeStateOf,
  retimingOf,
  sensorBones,
  spanOf,
  timeMapFresh,
  timeMapOf,
  warpInputs,
  withDtwMap,
  withRetiming,
  type Span,
} from '../session/retiming';
import type { ClipPlayback } from './ClipPanel';
import { axisOf, fitView, panBy, pinchView, zoomAt, ZOOM_STEP, type View } from './peakView';
import { DtwSuperseded, pageDtwRunner, type DtwKnots, type DtwRunner } from './retimeDtwJob';
import { Button, Select } from './kit/kit';

type ClipKeysPublic = components['schemas']['ClipKeysPublic'];
type Track = 'clip' | 'take';

const SNAP_PX = 12; // a click or drag this close to a detected peak lands on it
const OTHER_SNAP_S = 0.25; // the other end of a new pair snaps to a peak this close, s
const DOUBLE_TAP_MS = 400;
const DOUBLE_TAP_PX = 24;
const DRAG_START_PX = 4;
const WHEEL_NOTCH = 100; // deltaY of one wheel notch (one ZOOM_STEP)
const SENSOR_COUNT = 5;

const METHODS: { value: WarpMethod; label: string }[] = [
  { value: 'linear', label: 'Linear (the paper)' },
  { value: 'smooth', label: 'Smooth (monotone cubic)' },
  { value: 'dtw' as const, label: 'DTW (follows the curves)' },
];

interface Prepared {
  clip: TrackData & { fps: number };
  take: TrackData;
  clipPeaks: Peaks;
  takePeaks: Peaks;
  durationS: number; // the clip's
  playback: { frames: number; quat: Float32Array };
  points: Float64Array; // the clip's sensor points per frame (dtw resynthesises from them)
  rotations: Float64Array; // their bones' orientations per frame (dtw's turn channels)
  K: number;
  rides: string; // the sensor rides they were made for (JSON), to match a saved retiming's
  sensors: number[];
  problem: string | null; // why nothing can be compared, for a person
}

function nearest(values: readonly number[], x: number, within: number): number | null {
  let best: number | null = null;
  for (const v of values) {
    if (Math.abs(v - x) <= within && (best === null || Math.abs(v - x) < Math.abs(best - x))) {
      best = v;
    }
  }
  return best;
}

const fmt = (s: number) => s.toFixed(2);

/** What the clip beside the take plays while dtw aligns again, in one sentence. */
export function besideWhileAligning(clip: { time_map?: { method: string } | null }): string {
  return clip.time_map?.method === 'dtw'
    ? 'Until its map arrives, the clip beside the take plays the last dtw map.'
    : 'Until its map arrives, the clip beside the take plays the linear stand-in through the pairs.';
}
const ridesKeyOf = (rides: readonly SensorRide[]) =>
  JSON.stringify(rides.map((r) => [r.bone, r.sensor]));

export function PeakTimelinePanel({
  token,
  doc,
  docRef,
  editable,
  takeId,
  frames,
  spec,
  timeS,
  onChange,
  onPlay,
}: {
  token: string;
  doc: SessionDoc;
  docRef: { readonly current: SessionDoc | null };
  editable: boolean;
  takeId: string | null;
  frames: Frames;
  spec: RigSpec;
  timeS: number; // the playhead, s from the take's first frame
  onChange: (doc: SessionDoc) => void;
  onPlay: (playback: ClipPlayback | null) => void;
}) {
  const [clipId, setClipId] = useState<string | null>(() => retimedClip(doc, takeId));
  const [keys, setKeys] = useState<ClipKeysPublic | null>(null);
  const [tl, setTl] = useState<PeakTimeline>(() => peakTimeline());
  const [selected, setSelected] = useState<number | null>(null);
  const [message, setMessage] = useState('');
  const [preview, setPreview] = useState<readonly TimedPair[] | null>(null);
  const [spanPreview, setSpanPreview] = useState<TakeSpan | null>(null);
  const [view, setView] = useState<View | null>(null); // null: the whole take
  const [ready, setReady] = useState<string | null>(null); // the clip whose pairs are loaded
  const [aligning, setAligning] = useState(false); // the dtw runs (in its worker)
  const dtwRunner = useRef<DtwRunner | null>(null);
  const canvas = useRef<HTMLCanvasElement>(null);
  const drawer = useRef<PeakTracks | null>(null);
  const tracksEl = useRef<HTMLDivElement>(null);
  const savedTl = useRef<PeakTimeline | null>(null); // the state the document holds
  const clip = doc.clips.find((c) => c.id === clipId) ?? null;
  const method = tl.method;

  // the clip's keys (for its curve and its playback)
  useEffect(() => {
    setKeys(null);
    if (!clipId) return;
    const abort = new AbortController();
    const url = `/api/s/${encodeURIComponent(token)}/clips/${encodeURIComponent(clipId)}`;
    fetch(url, { signal: abort.signal }).then(
      async (r) => {
        if (!r.ok) {
          setMessage(`The clip's keys cannot be read (${r.status}): import it again.`);
          return;
        }
        setKeys((await r.json()) as ClipKeysPublic);
      },
      () => undefined,
    );
    return () => abort.abort();
  }, [clipId, token]);

  // the saved retiming, when there is one, as soon as the clip is chosen; and again when the
  // document's retiming is not what this panel last saved or loaded (a document opened anew
  // under it, e.g. after a clip import, holding another tab's edit): the panel follows the
  // document then, rather than keeping, and never saving, a timeline the document has left
  const docRetiming = useMemo(
    () => (clipId && takeId ? retimingOf(doc, clipId, takeId) : null),
    [doc, clipId, takeId],
  );
  const docStateKey = useMemo(
    () => (docRetiming ? retimeKey(retimeStateOf(docRetiming)) : null),
    [docRetiming],
  );
  const loadedFor = useRef<{ clip: string | null; take: string | null } | null>(null);
  const shelf = useRef(new TimelineShelf()); // each clip's timeline and undo history, kept
  const tlNow = useRef(tl); // the timeline shown, for the reload below (not one of its inputs)
  tlNow.current = tl;
  const readyNow = useRef(ready);
  readyNow.current = ready;
  useEffect(() => {
    const same = loadedFor.current?.clip === clipId && loadedFor.current?.take === takeId;
    const held = savedTl.current;
    if (same) {
      // this panel's own save, or no change: nothing to load
      if (!docStateKey || (held && docStateKey === retimeKey(held))) return;
    }
    // another clip (or take) chosen: the timeline left, history and all, is kept for coming back
    const left = loadedFor.current;
    if (!same && left?.clip && left.take && readyNow.current === left.clip) {
      shelf.current.leave(left.clip, left.take, tlNow.current);
    }
    loadedFor.current = { clip: clipId, take: takeId };
    setSelected(null);
    const saved = clipId && takeId ? retimingOf(docRef.current ?? doc, clipId, takeId) : null;
    if (same && held && saved && readyNow.current === clipId) {
      // changed elsewhere while this timeline was in use: the other tab's retiming becomes one
      // more step of this timeline's history (Undo goes back to this tab's, the steps before
      // it stay), as Blender and Maya keep one undo history per document
      const next = adoptElsewhere(tlNow.current, retimeStateOf(saved));
      savedTl.current = next;
      setTl(next);
      setMessage(
        'Another tab changed this retiming: the timeline shows its version now, and Undo ' +
          'goes back to yours.',
      );
      return;
    }
    if (!same) setView(null);
    setReady(null);
    if (!clipId || !saved) {
      savedTl.current = null;
      setTl(peakTimeline());
      return;
    }
    const state = retimeStateOf(saved);
    // back on a clip: its timeline as it was left, its undo history with it (a change saved
    // elsewhere meanwhile one more step); else no history yet (the timeline had not been
    // shown, its clip's keys still loading)
    const loaded =
      !same && takeId
        ? shelf.current.enter(clipId, takeId, state)
        : peakTimeline(state.pairs, state);
    savedTl.current = loaded;
    setTl(loaded);
    setMessage(same ? 'The timeline was changed elsewhere: it shows the saved one now.' : '');
    setReady(clipId);
    // eslint-disable-next-line react-hooks/exhaustive-deps
  }, [clipId, takeId, docStateKey]);

  const boneMap = clip?.bone_map;
  const assignment = doc.sensor_assignment;
  // the same rides keep the same curves (an undo or a reload makes equal arrays anew)
  const ridesKey = ridesKeyOf(tl.sensorPairs);
  // eslint-disable-next-line react-hooks/exhaustive-deps
  const rides = useMemo(() => tl.sensorPairs, [ridesKey]);
  const prepared = useMemo((): Prepared | null => {
    if (!clip || !keys || keys.clip.id !== clip.id || frames.n < 2) return null;
    const bones = sensorBones(
      { ...doc, sensor_assignment: assignment },
      { ...clip, bone_map: boneMap ?? {} },
      rides,
    );
    const playback = clipBoneQuats(
      {
        fps: clip.fps,
        joints: keys.clip.joints,
        restDirM: keys.rest_dir_m.flat(),
        quatXyzw: keys.quat_xyzw,
      },
      boneMap ?? {},
      spec.names,
    );
    const K = bones.length;
    const points = sensorPoints(
      playback.quat,
      playback.frames,
      spec,
      bones.map((b) => b.boneIndex),
    );
    const rotations = sensorBoneRotations(
      playback.quat,
      playback.frames,
      spec.parents.length,
      bones.map((b) => b.boneIndex),
    );
    const clipCurve = pointsCurveG(points, K, clip.fps);
    const clipT = Array.from(clipCurve, (_, i) => i / clip.fps);
    const sensors = bones.map((b) => b.sensor);
    const takeCurve = takeCurveG(frames.columns, frames.n, sensors);
    const takeHz = frameRateHz(frames.t);
    const clipPeaks = findCurvePeaks(clipCurve, clip.fps);
    const takePeaks = findCurvePeaks(takeCurve, takeHz, frames.t);
    const t0 = frames.t[0] as number;
    const t1 = frames.t[frames.n - 1] as number;
    const durationS = Math.max(clip.duration_s, (playback.frames - 1) / clip.fps);
    return {
      clip: {
        curve: clipCurve,
        t: clipT,
        t0: 0,
        duration: durationS,
        peaks: clipPeaks.tS,
        fps: clip.fps,
      },
      take: { curve: takeCurve, t: frames.t, t0, duration: t1 - t0, peaks: takePeaks.tS },
      clipPeaks,
      takePeaks,
      durationS,
      playback,
      points,
      rotations,
      K,
      rides: ridesKey,
      sensors,
      problem: K
        ? null
        : 'no bone has both a sensor and a clip joint: choose the joint a sensor rides on ' +
          'under Sensors compared, or map the clip joints in Animation clips',
    };
    // the document's other parts do not change the curves
    // eslint-disable-next-line react-hooks/exhaustive-deps
  }, [clip?.id, clip?.fps, clip?.duration_s, keys, boneMap, assignment, frames, spec, rides]);

  const takeFirst = prepared?.take.t0 ?? 0;
  const takeLast = prepared ? prepared.take.t0 + prepared.take.duration : 0;
  const spanFor = useCallback(
    (chosen: TakeSpan | null): Span | null =>
      prepared ? spanOf(chosen, takeFirst, takeLast, prepared.durationS) : null,
    [prepared, takeFirst, takeLast],
  );
  const span = spanFor(spanPreview ?? tl.span);
  // with dtw and no span chosen, the span the warp uses is the part of the take its saved map
  // covers (dtw found where the clip plays): the handles and the clip's strip show that one,
  // marked "found by dtw", until a handle is dragged, which pins it (while dtw aligns again,
  // the last one found)
  const fresh = useMemo(
    () => Boolean(clip && takeId && timeMapFresh(doc, clip.id, takeId)),
    [doc, clip, takeId],
  );
  const tlKey = useMemo(() => retimeKey(tl), [tl]);
  const lastFound = useRef<{ clip: string; span: TakeSpan } | null>(null);
  let found: TakeSpan | null = null;
  if (clip && !spanPreview && !tl.span && tl.method === 'dtw') {
    const tt = clip.time_map?.take_t ?? [];
    // (the document's map, once it holds this very timeline: not on the render before its save)
    const inSync = docStateKey !== null && docStateKey === tlKey;
    if (fresh && inSync && clip.time_map?.method === 'dtw' && tt.length >= 2) {
      found = { startS: tt[0] as number, endS: tt[tt.length - 1] as number };
      lastFound.current = { clip: clip.id, span: found };
    } else if (lastFound.current?.clip === clip.id) found = lastFound.current.span;
  }
  const shownSpan = found ? spanFor(found) : span;
  const full = useMemo(() => fitView(takeFirst, takeLast), [takeFirst, takeLast]);
  const shownView = view ?? full;
  const axis = shownSpan ? axisOf(shownView, shownSpan) : null;

  // dtw: over a span the user chose, dtw looks for the clip inside it and its map is carried
  // to the span's ends (retiming.ts knotsOverSpan); over the whole take, the span the clip
  // plays over is found as accmocap retime finds it, and the map covers that
  const mapFor = useCallback(
    (
      pairs: readonly TimedPair[],
      m: WarpMethod,
      sp: Span | null,
      dtw: DtwKnots = null,
      chosen = false,
    ) => {
      if (!prepared || !sp) return null;
      const knots = m === 'dtw' && dtw && chosen ? knotsOverSpan(dtw, sp) : dtw;
      return timeMapOf(pairs, m, sp, knots);
    },
    [prepared],
  );

  // the pairs proposed (and saved) the first time this clip is retimed on this take
  useEffect(() => {
    if (!prepared || !clipId || !takeId || ready === clipId) return;
    if (retimingOf(docRef.current ?? doc, clipId, takeId)) return; // loaded above
    const sp = spanFor(null) as Span;
    const proposed = proposeFor(prepared.takePeaks, prepared.clipPeaks, sp);
    const pairs = mergePins(proposed, [], PIN_GAP_S);
    savedTl.current = null; // to be saved
    setTl(peakTimeline(pairs));
    setMessage(
      prepared.problem
        ? `Nothing to compare: ${prepared.problem}.`
        : `${pairs.length} pairs proposed from ${prepared.takePeaks.tS.length} take peaks and ` +
            `${prepared.clipPeaks.tS.length} clip peaks.`,
    );
    setReady(clipId);
  }, [prepared, clipId, takeId, ready, doc, docRef, spanFor]);

  // every edit (pairs, method, span, sensor pairs, an undo) is saved at once with its time map;
  // with dtw, the map saved at once is the linear one through the pairs, stored without the
  // inputs' hash (stale), and the dtw's own map follows when it arrives (below)
  useEffect(() => {
    if (!editable || !clipId || !takeId || ready !== clipId || !prepared) return;
    if (savedTl.current === tl) return;
    const d = docRef.current;
    const sp = spanFor(tl.span);
    const dtw = tl.method === 'dtw';
    const map = mapFor(tl.pairs, dtw ? 'linear' : tl.method, sp);
    if (!d || !map) return;
    savedTl.current = tl;
    onChange(withRetiming(d, clipId, takeId, tl, map, !dtw));
  }, [tl, prepared, ready, editable, clipId, takeId, docRef, mapFor, spanFor, onChange]);

  // a dtw retiming whose saved map is not drawn from its present inputs (just edited here; or
  // saved by a page reloaded, or by another tab, before its dtw arrived) is aligned again in
  // the worker (retimeDtwJob.ts), and its map saved when it arrives, if the retiming is still
  // the one it was computed for (session/retiming.ts withDtwMap)
  const staleDtw = useMemo(
    () =>
      editable &&
      clip &&
      takeId &&
      docRetiming?.method === 'dtw' &&
      !timeMapFresh(doc, clip.id, takeId)
        ? warpInputs(doc, clip, docRetiming)
        : null,
    [editable, clip, takeId, docRetiming, doc],
  );
  useEffect(() => {
    if (!staleDtw || !clipId || !takeId || ready !== clipId || !prepared) return;
    const r = retimingOf(docRef.current ?? doc, clipId, takeId);
    if (!r) return;
    const state = retimeStateOf(r);
    if (prepared.rides !== ridesKeyOf(state.sensorPairs)) return; // its curves are coming
    const sp = spanFor(state.span);
    if (!sp) return;
    const chosen = state.span !== null;
    const saveMap = (knots: DtwKnots): void => {
      const d = docRef.current;
      // dtw's map does not depend on the unpinned pairs; its refusal's linear warp does: drawn
      // through the pairs the document holds now (they may have changed while dtw ran)
      const pairs = knots ? state.pairs : (retimingOf(d ?? doc, clipId, takeId)?.pairs ?? []);
      const map = mapFor(pairs, 'dtw', sp, knots, chosen);
      const next = d && map ? withDtwMap(d, clipId, takeId, staleDtw, map, !knots) : null;
      if (next) onChange(next);
    };
    let live = true;
    setAligning(true);
    dtwRunner.current ??= pageDtwRunner();
    dtwRunner.current.run({ ...prepared, span: sp }, frames, state.pairs).then(
      (knots) => {
        if (!live) return;
        setAligning(false);
        saveMap(knots);
      },
      (error: Error) => {
        if (!live || error instanceof DtwSuperseded) return;
        setAligning(false);
        // a warp dtw cannot draw (its own refusal) leaves the linear one, said in a sentence
        console.warn('dtw refused, the linear warp is kept:', error);
        setMessage(
          'dtw could not draw a warp here, so the linear one is saved: move or delete a pin ' +
            'near the span’s ends, or choose another warp.',
        );
        saveMap(null);
      },
    );
    return () => {
      live = false;
      dtwRunner.current?.cancel();
      setAligning(false);
    };
    // the document's other parts do not start another alignment
    // eslint-disable-next-line react-hooks/exhaustive-deps
  }, [staleDtw, prepared, ready, clipId, takeId, docRef, mapFor, spanFor, onChange, frames]);
  useEffect(() => () => dtwRunner.current?.dispose(), []);

  // the clip plays beside the take on the take's clock, through the document's time map
  const timeMap = clip?.time_map ?? null;
  useEffect(() => {
    if (!clip || !prepared) {
      onPlay(null);
      return;
    }
    onPlay({
      id: clip.id,
      fps: clip.fps,
      frames: prepared.playback.frames,
      quat: prepared.playback.quat,
      timeMap,
      beside: true,
    });
  }, [clip?.id, clip?.fps, prepared, timeMap, onPlay]); // eslint-disable-line react-hooks/exhaustive-deps
  useEffect(() => () => onPlay(null), [onPlay]);

  const apply = useCallback((r: EditResult): boolean => {
    if (r.refused) {
      setMessage(`Refused: ${r.refused}.`);
      return false;
    }
    setMessage(
      r.dropped
        ? `${r.dropped} pair${r.dropped === 1 ? '' : 's'} outside the span removed (Undo brings ` +
            `${r.dropped === 1 ? 'it' : 'them'} back).`
        : '',
    );
    setTl(r.timeline);
    return true;
  }, []);

  const doUndo = useCallback(() => {
    setTl((t) => undo(t));
    setSelected(null);
    setMessage('');
  }, []);
  const doRedo = useCallback(() => {
    setTl((t) => redo(t));
    setSelected(null);
    setMessage('');
  }, []);
  const removeSelected = useCallback(() => {
    if (selected === null) return;
    if (apply(deletePair(tl, selected))) setSelected(null);
  }, [selected, tl, apply]);

  // Ctrl/Cmd+Z (Shift: redo) anywhere on the page but in a text field
  const keyRef = useRef({ doUndo, doRedo });
  keyRef.current = { doUndo, doRedo };
  useEffect(() => {
    if (!clipId) return;
    const onKey = (e: KeyboardEvent) => {
      if (!(e.ctrlKey || e.metaKey) || e.key.toLowerCase() !== 'z') return;
      const el = e.target as HTMLElement | null;
      if (el && /^(INPUT|TEXTAREA|SELECT)$/.test(el.tagName)) return;
      e.preventDefault();
      if (e.shiftKey) keyRef.current.doRedo();
      else keyRef.current.doUndo();
    };
    window.addEventListener('keydown', onKey);
    return () => window.removeEventListener('keydown', onKey);
  }, [clipId]);

  const pairs = preview ?? tl.pairs;

  // draw
  useEffect(() => {
    if (!canvas.current || !prepared || !axis || !span) return;
    drawer.current ??= new PeakTracks(canvas.current);
    const t = prepared.take.t0 + timeS;
    // the saved map where there is one; a map through the pairs is built only without it
    const map = timeMap ?? mapFor(pairs, method === 'dtw' ? 'linear' : method, span);
    drawer.current.draw(
      prepared.clip,
      prepared.take,
      pairs,
      selected,
      {
        take: t,
        source: map ? warpAt('linear', map.take_t, map.source_t, t) : 0,
      },
      axis,
      span,
    );
  });

  // -- zoom: the wheel over the tracks (a native listener: React's wheel is passive) ---------
  const viewRef = useRef({ shownView, full, axis });
  viewRef.current = { shownView, full, axis };
  const hasTracks = Boolean(clip && prepared);
  useEffect(() => {
    const el = tracksEl.current;
    if (!el) return;
    const onWheel = (e: WheelEvent) => {
      const { shownView: v, full: f, axis: a } = viewRef.current;
      if (!a) return;
      e.preventDefault();
      const rect = el.getBoundingClientRect();
      if (Math.abs(e.deltaX) > Math.abs(e.deltaY) || e.shiftKey) {
        const d = Math.abs(e.deltaX) > Math.abs(e.deltaY) ? e.deltaX : e.deltaY;
        setView(panBy(v, f, (d / (rect.width || 1)) * (v.t1 - v.t0)));
      } else {
        const at = a.takeAt((e.clientX - rect.left) / (rect.width || 1));
        setView(zoomAt(v, f, ZOOM_STEP ** (-e.deltaY / WHEEL_NOTCH), at));
      }
    };
    el.addEventListener('wheel', onWheel, { passive: false });
    return () => el.removeEventListener('wheel', onWheel);
  }, [hasTracks]);
  const zoomBy = (factor: number) =>
    setView(zoomAt(shownView, full, factor, (shownView.t0 + shownView.t1) / 2));

  // -- pointer: drag markers and span handles, pan / pinch and double-click / double-tap tracks
  const drag = useRef<{
    index: number;
    track: Track;
    base: PeakTimeline;
    x0: number;
    moved: boolean;
    result: EditResult | null;
    to: { take_t: number; source_t: number } | null;
  } | null>(null);
  const spanDrag = useRef<{ end: 'start' | 'end'; x0: number; moved: boolean } | null>(null);
  const gesture = useRef<{
    points: Map<number, number>; // pointer id -> clientX
    pan: { x0: number; view0: View; moved: boolean } | null;
    pinch: { view0: View; ids: [number, number]; from: [number, number] } | null;
  }>({ points: new Map(), pan: null, pinch: null });
  const lastTap = useRef<{ ms: number; x: number; track: Track } | null>(null);

  const fractionAt = (clientX: number): number => {
    const rect = tracksEl.current?.getBoundingClientRect();
    return rect ? (clientX - rect.left) / (rect.width || 1) : 0;
  };

  const timeAt = (track: Track, clientX: number, snap: boolean): number => {
    if (!prepared || !axis) return 0;
    const f = Math.min(Math.max(fractionAt(clientX), 0), 1);
    const data = track === 'clip' ? prepared.clip : prepared.take;
    const raw = track === 'clip' ? axis.clipAt(f) : axis.takeAt(f);
    const t = Math.min(Math.max(raw, data.t0), data.t0 + data.duration);
    if (!snap) return t;
    const width = tracksEl.current?.getBoundingClientRect().width || 1;
    const perPx = Math.abs(
      (track === 'clip' ? axis.clipAt(1) - axis.clipAt(0) : axis.takeAt(1) - axis.takeAt(0)) /
        width,
    );
    return nearest(data.peaks, t, SNAP_PX * perPx) ?? t;
  };

  const onMarkerDown = (e: ReactPointerEvent<HTMLButtonElement>, index: number, track: Track) => {
    setSelected(index);
    e.stopPropagation();
    if (!editable) return;
    e.currentTarget.setPointerCapture(e.pointerId);
    drag.current = { index, track, base: tl, x0: e.clientX, moved: false, result: null, to: null };
  };
  const onMarkerMove = (e: ReactPointerEvent<HTMLButtonElement>) => {
    const d = drag.current;
    if (!d) return;
    if (!d.moved && Math.abs(e.clientX - d.x0) < DRAG_START_PX) return;
    d.moved = true;
    const p = d.base.pairs[d.index];
    if (!p) return;
    const time = timeAt(d.track, e.clientX, true);
    const to = {
      take_t: d.track === 'take' ? time : p.take_t,
      source_t: d.track === 'clip' ? time : p.source_t,
    };
    const r = movePair(d.base, d.index, to.take_t, to.source_t);
    if (r.refused) {
      // dropped here, the drag is refused as a whole: the marker goes back
      setMessage(`Refused: ${r.refused}.`);
      d.result = null;
      setPreview(null);
    } else {
      setMessage('');
      d.result = r;
      d.to = to;
      setPreview(r.timeline.pairs);
    }
  };
  const onMarkerUp = (e: ReactPointerEvent<HTMLButtonElement>) => {
    const d = drag.current;
    drag.current = null;
    setPreview(null);
    if (e.currentTarget.hasPointerCapture(e.pointerId)) {
      e.currentTarget.releasePointerCapture(e.pointerId);
    }
    if (d?.moved && d.result && d.to) {
      const { take_t, source_t } = d.to;
      apply(d.result);
      const index = d.result.timeline.pairs.findIndex(
        (p) => p.take_t === take_t && p.source_t === source_t,
      );
      setSelected(index >= 0 ? index : null);
    }
  };

  const addAt = (track: Track, clientX: number) => {
    if (!prepared || !span) return;
    const map = timeMapOf(tl.pairs, 'linear', span);
    const usedT = tl.pairs.map((p) => p.take_t);
    const usedS = tl.pairs.map((p) => p.source_t);
    const freeTake = prepared.take.peaks.filter((t) => !usedT.includes(t));
    const freeClip = prepared.clip.peaks.filter((s) => !usedS.includes(s));
    let t: number;
    let s: number;
    if (track === 'clip') {
      s = timeAt('clip', clientX, true);
      const guess = inverseAt(map, s);
      t = nearest(freeTake, guess, OTHER_SNAP_S) ?? guess;
    } else {
      t = timeAt('take', clientX, true);
      const guess = warpAt('linear', map.take_t, map.source_t, t);
      const speed = span.durationS / (span.endS - span.startS || 1);
      s = nearest(freeClip, guess, OTHER_SNAP_S * speed) ?? guess;
    }
    if (!(t > span.startS && t < span.endS)) {
      setMessage('Refused: a pair must lie inside the warp span: drag the span wider first.');
      return;
    }
    const r = addPair(tl, t, s);
    if (apply(r))
      setSelected(r.timeline.pairs.findIndex((p) => p.take_t === t && p.source_t === s));
  };

  const onTracksDown = (e: ReactPointerEvent<HTMLDivElement>) => {
    if ((e.target as HTMLElement).closest('button')) return;
    const g = gesture.current;
    g.points.set(e.pointerId, e.clientX);
    e.currentTarget.setPointerCapture(e.pointerId);
    if (g.points.size === 2) {
      const ids = [...g.points.keys()] as [number, number];
      const xs = ids.map((id) => fractionAt(g.points.get(id) as number)) as [number, number];
      g.pinch = { view0: shownView, ids, from: xs };
      g.pan = null;
      lastTap.current = null;
      return;
    }
    if (g.points.size > 2) return;
    g.pan = { x0: e.clientX, view0: shownView, moved: false };
    const track = (e.target as HTMLElement).dataset.track as Track | undefined;
    if (!track || !editable) return;
    const now = performance.now();
    const last = lastTap.current;
    if (
      last &&
      last.track === track &&
      now - last.ms < DOUBLE_TAP_MS &&
      Math.abs(e.clientX - last.x) < DOUBLE_TAP_PX
    ) {
      lastTap.current = null;
      addAt(track, e.clientX);
    } else {
      lastTap.current = { ms: now, x: e.clientX, track };
      setSelected(null);
    }
  };
  const onTracksMove = (e: ReactPointerEvent<HTMLDivElement>) => {
    const g = gesture.current;
    if (!g.points.has(e.pointerId)) return;
    g.points.set(e.pointerId, e.clientX);
    if (g.pinch) {
      const [a, b] = g.pinch.ids;
      const xa = g.points.get(a);
      const xb = g.points.get(b);
      if (xa === undefined || xb === undefined) return;
      setView(
        pinchView(
          g.pinch.view0,
          full,
          g.pinch.from[0],
          g.pinch.from[1],
          fractionAt(xa),
          fractionAt(xb),
        ),
      );
    } else if (g.pan) {
      const dx = e.clientX - g.pan.x0;
      if (!g.pan.moved && Math.abs(dx) < DRAG_START_PX) return;
      g.pan.moved = true;
      lastTap.current = null;
      const w = g.pan.view0.t1 - g.pan.view0.t0;
      const width = tracksEl.current?.getBoundingClientRect().width || 1;
      setView(panBy(g.pan.view0, full, (-dx / width) * w));
    }
  };
  const onTracksUp = (e: ReactPointerEvent<HTMLDivElement>) => {
    const g = gesture.current;
    g.points.delete(e.pointerId);
    if (e.currentTarget.hasPointerCapture(e.pointerId)) {
      e.currentTarget.releasePointerCapture(e.pointerId);
    }
    if (g.points.size < 2) g.pinch = null;
    if (g.points.size === 0) g.pan = null;
  };

  const onMarkerKey = (e: ReactKeyboardEvent<HTMLButtonElement>, index: number, track: Track) => {
    if (!editable) return;
    if (e.key === 'Delete' || e.key === 'Backspace') {
      e.preventDefault();
      if (apply(deletePair(tl, index))) setSelected(null);
    } else if ((e.key === 'ArrowLeft' || e.key === 'ArrowRight') && prepared) {
      e.preventDefault();
      const p = tl.pairs[index];
      if (!p) return;
      const step =
        (e.key === 'ArrowLeft' ? -1 : 1) *
        (track === 'clip' ? 1 / prepared.clip.fps : 1 / frameRateHz(frames.t));
      apply(
        movePair(
          tl,
          index,
          track === 'take' ? p.take_t + step : p.take_t,
          track === 'clip' ? p.source_t + step : p.source_t,
        ),
      );
    }
  };

  // -- the span's handles ---------------------------------------------------------------------
  /** The span with one end at t (in the take, at least MIN_SPAN_S from the other end). */
  const spanWith = (end: 'start' | 'end', t: number): TakeSpan | null => {
    const now = shownSpan; // a span dtw found is where a drag starts from
    if (!now) return null;
    return end === 'start'
      ? { startS: Math.min(Math.max(t, takeFirst), now.endS - MIN_SPAN_S), endS: now.endS }
      : { startS: now.startS, endS: Math.max(Math.min(t, takeLast), now.startS + MIN_SPAN_S) };
  };
  const onHandleDown = (e: ReactPointerEvent<HTMLButtonElement>, end: 'start' | 'end') => {
    e.stopPropagation();
    if (!editable) return;
    e.currentTarget.setPointerCapture(e.pointerId);
    spanDrag.current = { end, x0: e.clientX, moved: false };
  };
  const onHandleMove = (e: ReactPointerEvent<HTMLButtonElement>) => {
    const d = spanDrag.current;
    if (!d) return;
    if (!d.moved && Math.abs(e.clientX - d.x0) < DRAG_START_PX) return;
    d.moved = true;
    setSpanPreview(spanWith(d.end, timeAt('take', e.clientX, false)));
  };
  const onHandleUp = (e: ReactPointerEvent<HTMLButtonElement>) => {
    const d = spanDrag.current;
    spanDrag.current = null;
    if (e.currentTarget.hasPointerCapture(e.pointerId)) {
      e.currentTarget.releasePointerCapture(e.pointerId);
    }
    const next = d?.moved ? spanWith(d.end, timeAt('take', e.clientX, false)) : null;
    setSpanPreview(null);
    if (next) apply(setSpan(tl, next));
  };
  const onHandleKey = (e: ReactKeyboardEvent<HTMLButtonElement>, end: 'start' | 'end') => {
    if (!editable || !shownSpan) return;
    const at = end === 'start' ? shownSpan.startS : shownSpan.endS;
    const frame = 1 / frameRateHz(frames.t);
    let t: number | null = null;
    if (e.key === 'ArrowLeft' || e.key === 'ArrowRight') {
      t = at + (e.key === 'ArrowLeft' ? -1 : 1) * (e.shiftKey ? 10 : 1) * frame;
    } else if (e.key === 'Home') t = takeFirst;
    else if (e.key === 'End') t = takeLast;
    if (t === null) return;
    e.preventDefault();
    const next = spanWith(end, t);
    if (next) apply(setSpan(tl, next));
  };

  // -- the sensors compared: per sensor, the clip joint it rides on -----------------------
  const joints = useMemo(() => {
    const seen = new Set<string>();
    return Object.entries(boneMap ?? {}).flatMap(([joint, bone]) => {
      if (seen.has(bone) || !spec.names.includes(bone)) return [];
      seen.add(bone);
      return [{ value: bone, label: `${joint} (${bone.replaceAll('_', ' ')})` }];
    });
  }, [boneMap, spec.names]);
  const effectiveRides: readonly SensorRide[] =
    tl.sensorPairs.length || !clip
      ? tl.sensorPairs
      : defaultRides({ ...doc, sensor_assignment: assignment }, clip);
  const chooseRide = (sensor: number, bone: string) => {
    const others = effectiveRides.filter((r) => r.sensor !== sensor);
    apply(setSensorPairs(tl, bone ? [...others, { bone, sensor }] : others));
  };

  if (doc.clips.length === 0) return null;
  const t0 = prepared?.take.t0 ?? (frames.t[0] as number | undefined) ?? 0;
  const pct = (f: number) => `${100 * f}%`;
  const onScreen = (f: number) => f >= -0.001 && f <= 1.001;
  const zoomed = shownView.t0 > full.t0 + 1e-9 || shownView.t1 < full.t1 - 1e-9;

  return (
    <section className="peaks" aria-label="Peak timeline" data-testid="peak-timeline">
      <div className="peaks__bar">
        <Select
          label="Clip to retime"
          value={clipId ?? ''}
          options={[
            { value: '', label: '— none —' },
            ...doc.clips.map((c) => ({ value: c.id, label: c.name || c.id })),
          ]}
          onChange={(e) => {
            setClipId(e.target.value || null);
            setMessage('');
          }}
        />
        {clip && (
          <Select
            label="Warp"
            value={method}
            options={METHODS}
            disabled={!editable}
            onChange={(e) => apply(setMethod(tl, e.target.value as WarpMethod))}
          />
        )}
        {clip && editable && (
          <>
            <Button onClick={doUndo} disabled={tl.past.length === 0} title="Ctrl+Z">
              Undo
            </Button>
            <Button onClick={doRedo} disabled={tl.future.length === 0} title="Ctrl+Shift+Z">
              Redo
            </Button>
            <Button onClick={removeSelected} disabled={selected === null} variant="danger">
              Delete pair
            </Button>
            <Button
              onClick={() =>
                prepared &&
                span &&
                apply(
                  acceptProposals(
                    tl,
                    proposeFor(
                      prepared.takePeaks,
                      prepared.clipPeaks,
                      span,
                      tl.pairs.filter((p) => p.pinned),
                    ),
                    PIN_GAP_S,
                  ),
                )
              }
            >
              Propose pairs
            </Button>
          </>
        )}
        {clip && prepared && (
          <div className="peaks__zoom" role="group" aria-label="Zoom the peak timeline">
            <Button onClick={() => zoomBy(ZOOM_STEP)} title="or the mouse wheel, or pinch">
              Zoom in
            </Button>
            <Button onClick={() => zoomBy(1 / ZOOM_STEP)} disabled={!zoomed}>
              Zoom out
            </Button>
            <Button onClick={() => setView(null)} disabled={!zoomed} title="the whole take">
              Fit
            </Button>
          </div>
        )}
      </div>
      {clip && (
        <p className="peaks__message" role="status" data-testid="peaks-message">
          {(aligning && `Aligning with dtw… ${besideWhileAligning(clip)}`) ||
            message ||
            (prepared
              ? `${tl.pairs.length} pairs (${tl.pairs.filter((p) => p.pinned).length} pinned). ` +
                'Double-click or double-tap a track to add a pair, drag a marker to move it, ' +
                'select one and press Delete to remove it; wheel or pinch to zoom, drag a ' +
                'track to pan.'
              : 'Reading the clip…')}
        </p>
      )}
      {clip && prepared && axis && span && (
        <>
          <div
            className="peaks__tracks"
            ref={tracksEl}
            style={{ height: TRACKS_H }}
            data-testid="peak-tracks"
            data-view={`${shownView.t0 - t0},${shownView.t1 - t0}`}
            onPointerDown={onTracksDown}
            onPointerMove={onTracksMove}
            onPointerUp={onTracksUp}
            onPointerCancel={onTracksUp}
          >
            <canvas className="peaks__canvas" ref={canvas} aria-hidden="true" />
            {(['clip', 'take'] as const).map((track) => (
              <div
                key={track}
                className={`peaks__track peaks__track--${track}`}
                role="group"
                aria-label={track === 'clip' ? 'Clip peaks (clip time)' : 'Take peaks (take time)'}
                data-testid={`${track}-track`}
                data-track={track}
              >
                {pairs.map((p, i) => {
                  const time = track === 'clip' ? p.source_t : p.take_t;
                  const f = track === 'clip' ? axis.clip(time) : axis.take(time);
                  if (!onScreen(f)) return null;
                  const shown = track === 'clip' ? time : time - t0;
                  return (
                    <button
                      key={i}
                      type="button"
                      className={`peaks__marker${p.pinned ? ' peaks__marker--pin' : ''}`}
                      style={{ left: pct(f) }}
                      aria-label={`${track === 'clip' ? 'Clip' : 'Take'} marker ${i + 1} at ${fmt(shown)} s${p.pinned ? ', pinned' : ''}`}
                      aria-pressed={selected === i}
                      onPointerDown={(e) => onMarkerDown(e, i, track)}
                      onPointerMove={onMarkerMove}
                      onPointerUp={onMarkerUp}
                      onPointerCancel={onMarkerUp}
                      onKeyDown={(e) => onMarkerKey(e, i, track)}
                    />
                  );
                })}
              </div>
            ))}
          </div>
          <div
            className="peaks__span"
            role="group"
            aria-label="Clip span on the take (take time): where the clip's first and last frame land"
            data-testid="span-track"
          >
            <div
              className={`peaks__span-strip${found ? ' peaks__span-strip--found' : ''}`}
              aria-hidden="true"
              style={{
                left: pct(Math.max(0, axis.take((shownSpan ?? span).startS))),
                right: pct(Math.max(0, 1 - axis.take((shownSpan ?? span).endS))),
              }}
            />
            {(['start', 'end'] as const).map((end) => {
              const sp = shownSpan ?? span;
              const at = end === 'start' ? sp.startS : sp.endS;
              const f = axis.take(at);
              if (!onScreen(f)) return null;
              return (
                <button
                  key={end}
                  type="button"
                  className={`peaks__handle peaks__handle--${end}${found ? ' peaks__handle--found' : ''}`}
                  style={{ left: pct(f) }}
                  aria-label={`Span ${end} at ${fmt(at - t0)} s${found ? ', found by dtw' : ''}`}
                  title={
                    (found ? 'found by dtw: drag it to pin the span; ' : '') +
                    'drag, or the arrow keys (Shift: 10 frames), Home / End'
                  }
                  disabled={!editable}
                  onPointerDown={(e) => onHandleDown(e, end)}
                  onPointerMove={onHandleMove}
                  onPointerUp={onHandleUp}
                  onPointerCancel={onHandleUp}
                  onKeyDown={(e) => onHandleKey(e, end)}
                />
              );
            })}
          </div>
          {editable && tl.span && (
            <div className="peaks__bar">
              <Button onClick={() => apply(setSpan(tl, null))}>Span the whole take</Button>
            </div>
          )}
          <fieldset className="peaks__sensors" disabled={!editable}>
            <legend>Sensors compared: the clip joint each sensor rides on</legend>
            {Array.from({ length: SENSOR_COUNT }, (_, sensor) => (
              <Select
                key={sensor}
                label={`Sensor ${sensor + 1} rides on`}
                value={effectiveRides.find((r) => r.sensor === sensor)?.bone ?? ''}
                options={[{ value: '', label: '— none —' }, ...joints]}
                onChange={(e) => chooseRide(sensor, e.target.value)}
              />
            ))}
          </fieldset>
        </>
      )}
    </section>
  );
}
