/**
 * The peak timeline (issue 14 item 2), under the session's timeline: retime an imported clip to
 * the take by pairs of acceleration peaks. Two tracks, the clip's peaks (clip time) and the
 * take's (take time), their curves drawn faintly behind (scene/PeakTracks.ts); the pairs' ends
 * are markers (buttons: role and name, 44 px targets) that can be dragged (the pair becomes a
 * pin), added by double-click or double-tap on a track and deleted (select it, then Delete or
 * the Delete pair button); pairs are proposed automatically and a pin overrides a proposal; a
 * pair that would cross another is refused with a sentence; Undo (Ctrl/Cmd+Z) and Redo. Each
 * edit is saved in the document (retiming + the clip's time map, autosave with If-Match) and the
 * clip plays beside the take on the take's clock through that map.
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
  deletePair,
  movePair,
  peakTimeline,
  redo,
  undo,
  type EditResult,
  type PeakTimeline,
} from '../mocap/peakTimeline';
import { inverseAt, pointsCurveG, sensorPoints, takeCurveG, warpAt } from '../mocap/retimeCurves';
import { frameRateHz } from '../mocap/smoothing';
import type { WarpMethod } from '../mocap/warp';
import { PeakTracks, TRACKS_H, type TrackData } from '../scene/PeakTracks';
import type { RigSpec } from '../scene/Rig';
import type { SessionDoc } from '../session/document';
import type { Frames } from '../session/framesBinary';
import {
  PIN_GAP_S,
  proposeFor,
  retimedClip,
  retimingOf,
  sensorBones,
  timeMapOf,
  withRetiming,
  type Span,
} from '../session/retiming';
import type { ClipPlayback } from './ClipPanel';
import { dtwKnotsFor, DTW_AVAILABLE } from './retimeDtw';
import { Button, Select } from './kit/kit';

type ClipKeysPublic = components['schemas']['ClipKeysPublic'];
type Track = 'clip' | 'take';

const SNAP_PX = 12; // a click or drag this close to a detected peak lands on it
const OTHER_SNAP_S = 0.25; // the other end of a new pair snaps to a peak this close, s
const DOUBLE_TAP_MS = 400;
const DOUBLE_TAP_PX = 24;
const DRAG_START_PX = 4;

const METHODS: { value: WarpMethod; label: string }[] = [
  { value: 'linear', label: 'Linear (the paper)' },
  { value: 'smooth', label: 'Smooth (monotone cubic)' },
  ...(DTW_AVAILABLE ? [{ value: 'dtw' as const, label: 'DTW (follows the curves)' }] : []),
];

interface Prepared {
  clip: TrackData & { fps: number };
  take: TrackData;
  clipPeaks: Peaks;
  takePeaks: Peaks;
  span: Span;
  playback: { frames: number; quat: Float32Array };
  points: Float64Array; // the clip's sensor points per frame (dtw resynthesises from them)
  K: number;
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
  const [method, setMethod] = useState<WarpMethod>('linear');
  const [selected, setSelected] = useState<number | null>(null);
  const [message, setMessage] = useState('');
  const [preview, setPreview] = useState<readonly TimedPair[] | null>(null);
  const [ready, setReady] = useState<string | null>(null); // the clip whose pairs are loaded
  const canvas = useRef<HTMLCanvasElement>(null);
  const drawer = useRef<PeakTracks | null>(null);
  const tracksEl = useRef<HTMLDivElement>(null);
  const clip = doc.clips.find((c) => c.id === clipId) ?? null;
  const retiming = clip && takeId ? retimingOf(doc, clip.id, takeId) : null;

  // the clip's keys (for its curve and its playback)
  useEffect(() => {
    setKeys(null);
    setReady(null);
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

  const boneMap = clip?.bone_map;
  const assignment = doc.sensor_assignment;
  const prepared = useMemo((): Prepared | null => {
    if (!clip || !keys || keys.clip.id !== clip.id || frames.n < 2) return null;
    const bones = sensorBones(
      { ...doc, sensor_assignment: assignment },
      { ...clip, bone_map: boneMap ?? {} },
      retiming,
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
      span: { startS: t0, endS: t1, durationS },
      playback,
      points,
      K,
      sensors,
      problem: K
        ? null
        : 'no bone has both a sensor and a clip joint: map the clip joints of the bones with ' +
          'sensors in Animation clips',
    };
    // the document's other parts do not change the curves
    // eslint-disable-next-line react-hooks/exhaustive-deps
  }, [
    clip?.id,
    clip?.fps,
    clip?.duration_s,
    keys,
    boneMap,
    assignment,
    frames,
    spec,
    retiming?.sensor_pairs,
  ]);

  const mapFor = useCallback(
    (pairs: readonly TimedPair[], m: WarpMethod) => {
      if (!prepared) return null;
      const dtw = m === 'dtw' ? dtwKnotsFor(prepared, frames, pairs) : null;
      return timeMapOf(pairs, m, prepared.span, dtw);
    },
    [prepared, frames],
  );

  const save = useCallback(
    (pairs: readonly TimedPair[], m: WarpMethod) => {
      const d = docRef.current;
      const map = mapFor(pairs, m);
      if (!d || !editable || !clipId || !takeId || !map) return;
      onChange(withRetiming(d, clipId, takeId, pairs, m, map));
    },
    [docRef, mapFor, editable, clipId, takeId, onChange],
  );

  // the pairs: the saved ones, else proposed (and saved) the first time this clip is retimed
  useEffect(() => {
    if (!prepared || !clipId || !takeId || ready === clipId) return;
    const saved = retimingOf(docRef.current ?? doc, clipId, takeId);
    setSelected(null);
    if (saved) {
      setTl(peakTimeline(saved.pairs));
      setMethod(saved.method === 'dtw' && !DTW_AVAILABLE ? 'linear' : saved.method);
      setMessage('');
    } else {
      const proposed = proposeFor(prepared.takePeaks, prepared.clipPeaks, prepared.span);
      const pairs = mergePins(proposed, [], PIN_GAP_S);
      setTl(peakTimeline(pairs));
      setMethod('linear');
      save(pairs, 'linear');
      setMessage(
        prepared.problem
          ? `Nothing to compare: ${prepared.problem}.`
          : `${pairs.length} pairs proposed from ${prepared.takePeaks.tS.length} take peaks and ` +
              `${prepared.clipPeaks.tS.length} clip peaks.`,
      );
    }
    setReady(clipId);
  }, [prepared, clipId, takeId, ready, doc, docRef, save]);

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

  const apply = useCallback(
    (r: EditResult, m: WarpMethod = method): boolean => {
      if (r.refused) {
        setMessage(`Refused: ${r.refused}.`);
        return false;
      }
      setMessage('');
      setTl(r.timeline);
      save(r.timeline.pairs, m);
      return true;
    },
    [method, save],
  );

  const doUndo = useCallback(() => {
    const next = undo(tl);
    if (next === tl) return;
    setTl(next);
    setSelected(null);
    setMessage('');
    save(next.pairs, method);
  }, [tl, method, save]);
  const doRedo = useCallback(() => {
    const next = redo(tl);
    if (next === tl) return;
    setTl(next);
    setSelected(null);
    save(next.pairs, method);
  }, [tl, method, save]);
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
    if (!canvas.current || !prepared) return;
    drawer.current ??= new PeakTracks(canvas.current);
    const map = mapFor(pairs, method === 'dtw' ? 'linear' : method);
    const t = prepared.take.t0 + timeS;
    drawer.current.draw(prepared.clip, prepared.take, pairs, selected, {
      take: t,
      source: timeMap
        ? warpAt('linear', timeMap.take_t, timeMap.source_t, t)
        : map
          ? warpAt('linear', map.take_t, map.source_t, t)
          : 0,
    });
  });

  // -- pointer: drag markers, double-click / double-tap tracks ----------------------------
  const drag = useRef<{
    index: number;
    track: Track;
    base: PeakTimeline;
    x0: number;
    moved: boolean;
    result: EditResult | null;
    to: { take_t: number; source_t: number } | null;
  } | null>(null);
  const lastTap = useRef<{ ms: number; x: number; track: Track } | null>(null);

  const timeAt = (track: Track, clientX: number, snap: boolean): number => {
    const el = tracksEl.current;
    if (!el || !prepared) return 0;
    const rect = el.getBoundingClientRect();
    const f = Math.min(Math.max((clientX - rect.left) / (rect.width || 1), 0), 1);
    const data = track === 'clip' ? prepared.clip : prepared.take;
    const t = data.t0 + f * data.duration;
    if (!snap) return t;
    const within = (SNAP_PX / (rect.width || 1)) * data.duration;
    return nearest(data.peaks, t, within) ?? t;
  };

  const onMarkerDown = (e: ReactPointerEvent<HTMLButtonElement>, index: number, track: Track) => {
    setSelected(index);
    if (!editable) return;
    e.stopPropagation();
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
    if (!prepared) return;
    const map = timeMapOf(tl.pairs, 'linear', prepared.span);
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
      const speed = prepared.span.durationS / (prepared.span.endS - prepared.span.startS || 1);
      s = nearest(freeClip, guess, OTHER_SNAP_S * speed) ?? guess;
    }
    const r = addPair(tl, t, s);
    if (apply(r))
      setSelected(r.timeline.pairs.findIndex((p) => p.take_t === t && p.source_t === s));
  };

  const onTrackDown = (e: ReactPointerEvent<HTMLDivElement>, track: Track) => {
    if (e.target !== e.currentTarget || !editable) return;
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

  if (doc.clips.length === 0) return null;
  const t0 = prepared?.take.t0 ?? (frames.t[0] as number | undefined) ?? 0;
  const pct = (x: number, data: TrackData | undefined) =>
    data ? `${(100 * (x - data.t0)) / (data.duration || 1)}%` : '0%';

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
            setTl(peakTimeline());
            setMessage('');
          }}
        />
        {clip && (
          <Select
            label="Warp"
            value={method}
            options={METHODS}
            disabled={!editable}
            onChange={(e) => {
              const m = e.target.value as WarpMethod;
              setMethod(m);
              save(tl.pairs, m);
            }}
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
                apply(
                  acceptProposals(
                    tl,
                    proposeFor(
                      prepared.takePeaks,
                      prepared.clipPeaks,
                      prepared.span,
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
      </div>
      {clip && (
        <p className="peaks__message" role="status" data-testid="peaks-message">
          {message ||
            (prepared
              ? `${tl.pairs.length} pairs (${tl.pairs.filter((p) => p.pinned).length} pinned). ` +
                'Double-click or double-tap a track to add a pair, drag a marker to move it, ' +
                'select one and press Delete to remove it.'
              : 'Reading the clip…')}
        </p>
      )}
      {clip && prepared && (
        <div className="peaks__tracks" ref={tracksEl} style={{ height: TRACKS_H }}>
          <canvas className="peaks__canvas" ref={canvas} aria-hidden="true" />
          {(['clip', 'take'] as const).map((track) => (
            <div
              key={track}
              className={`peaks__track peaks__track--${track}`}
              role="group"
              aria-label={track === 'clip' ? 'Clip peaks (clip time)' : 'Take peaks (take time)'}
              data-testid={`${track}-track`}
              onPointerDown={(e) => onTrackDown(e, track)}
            >
              {pairs.map((p, i) => {
                const time = track === 'clip' ? p.source_t : p.take_t;
                const shown = track === 'clip' ? time : time - t0;
                return (
                  <button
                    key={i}
                    type="button"
                    className={`peaks__marker${p.pinned ? ' peaks__marker--pin' : ''}`}
                    style={{ left: pct(time, track === 'clip' ? prepared.clip : prepared.take) }}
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
      )}
    </section>
  );
}
