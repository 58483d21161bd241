/**
 * A session at /s/:token: the rig driven by the take's frames, played back with a timeline, the
 * twist handles (edit links only) and autosave with If-Match (a conflict is shown, never
 * overwritten). A view link opens the same page read-only: no handles, no edits.
 */
import { useCallback, useEffect, useMemo, useRef, useState } from 'react';
import { Link, useParams } from 'react-router-dom';
import { globalFromLimbQuaternion } from '../mocap/orientation';
import type { SensorRangeJson } from '../mocap/rangeCal';
import { RELIABLE_THRESHOLD } from '../mocap/reliability';
import { DEFAULT_CUTOFF_HZ, LowpassLive, frameRateHz } from '../mocap/smoothing';
import { solveFrames, type Solved } from '../mocap/solve';
import { TwistTrack } from '../mocap/twist';
import { Playback } from '../scene/Playback';
import { CLIP_BONE_COLOR, Rig, type RigSpec } from '../scene/Rig';
import { Timeline } from '../scene/Timeline';
import { Viewport } from '../scene/Viewport';
import {
  loadFrames,
  loadSession,
  rangeCalibration,
  recordingStatus,
  waitDecoded,
  type LoadedSession,
} from '../session/api';
import { Autosaver, type SaveState } from '../session/Autosaver';
import {
  POSITIONS,
  keysOf,
  playedTake,
  rigSpec,
  solveBones,
  withTake,
  withTwistKey,
  withoutTwistKeys,
  type SessionDoc,
} from '../session/document';
import type { Frames } from '../session/framesBinary';
import { liveFeed, type FrameFeed } from '../session/frameFeed';
import { CalibrationPanel } from './CalibrationPanel';
import { ClipPanel, type ClipPlayback } from './ClipPanel';
import { ExportPanel } from './ExportPanel';
import { clipTime } from '../mocap/clipPose';
import './session.css';

const DEG = 180 / Math.PI;
const SPEEDS = [0.25, 0.5, 1, 2, 4];
const CLIP_BESIDE_M = 0.9; // m along +y (the actor's left): where a clip plays beside the take

interface Loaded {
  session: LoadedSession;
  frames: Frames;
  solved: Solved;
  spec: RigSpec;
}

declare global {
  interface Window {
    /** For browser tests: the live scene objects of the open session. */
    __accmocap?: {
      viewport: Viewport | null;
      playback: Playback;
      handlePoint(bone: string, angleRad?: number): { x: number; y: number } | null;
      /** The live pose (x, y, z, w per bone), or null when not live. */
      liveQuat(): number[] | null;
      /** Every bone's end (x, y, z, metres) as the view shows it now. */
      boneEnds(): number[] | null;
    };
  }
}

function formatTime(s: number): string {
  const m = Math.floor(s / 60);
  return `${m}:${(s - 60 * m).toFixed(2).padStart(5, '0')}`;
}

export function SessionPage() {
  const { token = '' } = useParams();
  const [loaded, setLoaded] = useState<Loaded | null>(null);
  const [status, setStatus] = useState('Opening the session…');
  const [error, setError] = useState<string | null>(null);
  const [doc, setDoc] = useState<SessionDoc | null>(null);
  const [save, setSave] = useState<{ state: SaveState; message: string }>({
    state: 'saved',
    message: '',
  });
  const [clock, setClock] = useState({ time: 0, playing: false, speed: 1, twist: [] as number[] });
  const [glError, setGlError] = useState<string | null>(null);
  /** The recording played back: the session's take unless the viewer picked another. */
  const [takeId, setTakeId] = useState<string | null>(null);
  const [takeNames, setTakeNames] = useState<Record<string, string>>({});
  /** Bumped when the server changed the document (a clip imported or deleted): load again. */
  const [reload, setReload] = useState(0);
  /** The clip played instead of the take, or null (ClipPanel). */
  const clipRef = useRef<ClipPlayback | null>(null);
  const onPlayClip = useCallback((p: ClipPlayback | null) => {
    clipRef.current = p;
  }, []);

  const viewportHost = useRef<HTMLDivElement>(null);
  const timelineCanvas = useRef<HTMLCanvasElement>(null);
  const viewportRef = useRef<Viewport | null>(null);
  const playbackRef = useRef<Playback>(new Playback(new Float64Array(0)));
  const tracksRef = useRef<TwistTrack[]>([]);
  const docRef = useRef<SessionDoc | null>(null);
  const autosaverRef = useRef<Autosaver | null>(null);
  const timelineRef = useRef<Timeline | null>(null);
  const liveRef = useRef<{ feed: FrameFeed | null; quat: Float32Array } | null>(null);
  const [live, setLive] = useState<'off' | 'starting' | 'on'>('off');
  const [share, setShare] = useState<string | null>(null);

  const editable = loaded?.session.access === 'edit';

  // 1. load the session, wait for its take to be decoded, solve it
  useEffect(() => {
    const abort = new AbortController();
    (async () => {
      try {
        const session = await loadSession(token);
        const d = session.document;
        const take = takeId ?? playedTake(d);
        void Promise.all(
          d.takes.map(({ recording_id: id }) =>
            recordingStatus(id).then(
              (r) => [id, r.name || id] as const,
              () => [id, id] as const,
            ),
          ),
        ).then((pairs) => setTakeNames(Object.fromEntries(pairs)));
        let frames: Frames = {
          n: 0,
          t: new Float64Array(0),
          columns: Array.from({ length: 15 }, () => new Float32Array(0)),
          flags: new Uint8Array(0),
          calibrated: true,
        };
        if (take) {
          await waitDecoded(
            take,
            (s) =>
              setStatus(`Decoding the recording “${s.name}”: ${Math.round(100 * s.progress)} %`),
            abort.signal,
          );
          setStatus('Loading frames…');
          frames = await loadFrames(take, true);
        }
        const spec = rigSpec(d);
        const frameHz = frames.n > 1 ? frameRateHz(frames.t) : 60;
        const cutoff = d.smoothing_hz ?? DEFAULT_CUTOFF_HZ;
        const solved = solveFrames(frames.columns, frames.n, solveBones(d), {
          cutoffHz: cutoff > 0 && cutoff < frameHz / 2 ? cutoff : null,
          frameHz,
        });
        if (abort.signal.aborted) return;
        docRef.current = d;
        setDoc(d);
        setLoaded({ session, frames, solved, spec });
      } catch (e) {
        if (abort.signal.aborted) return;
        setError(e instanceof Error ? e.message : String(e));
      }
    })();
    return () => abort.abort();
  }, [token, takeId, reload]);

  // twist tracks follow the document
  useEffect(() => {
    if (!doc || !loaded) return;
    tracksRef.current = loaded.spec.names.map((name) => new TwistTrack(keysOf(doc, name)));
    timelineRef.current?.setKeys(doc.twist_keys.map((k) => k.t_s - playbackRef.current.start));
  }, [doc, loaded]);

  const changeDoc = useCallback((next: SessionDoc) => {
    docRef.current = next;
    setDoc(next);
    autosaverRef.current?.change(next);
  }, []);

  // 2. the scene, the timeline and the loop
  useEffect(() => {
    if (!loaded || !viewportHost.current || !timelineCanvas.current) return;
    const { frames, solved, spec, session } = loaded;
    const playback = new Playback(frames.t);
    playbackRef.current = playback;
    const B = spec.names.length;
    const twist = new Float64Array(B);
    const noTwist = new Float64Array(B); // a clip's keys carry their whole rotation
    let clipRig: Rig | null = null; // a clip shown beside the take
    let viewport: Viewport | null = null;
    let rig: Rig | null = null;
    try {
      viewport = new Viewport(viewportHost.current, session.access === 'edit');
      rig = new Rig(spec);
      viewport.setRig(rig);
      viewport.twistOf = (b) => twist[b] as number;
      viewport.onTwist = (b, theta) => {
        const d = docRef.current;
        if (!d) return;
        changeDoc(withTwistKey(d, spec.names[b] as string, playback.start + playback.time, theta));
      };
    } catch (e) {
      setGlError(
        `The 3D view needs WebGL, which this browser did not give (${e instanceof Error ? e.message : String(e)}).`,
      );
    }
    viewportRef.current = viewport;
    const timeline = new Timeline(timelineCanvas.current, frames.t, solved.reliability, (t) => {
      playback.seek(t);
    });
    timelineRef.current = timeline;
    timeline.setKeys((docRef.current?.twist_keys ?? []).map((k) => k.t_s - playback.start));
    window.__accmocap = {
      viewport,
      playback,
      handlePoint: (bone, angle = 0) => {
        const b = spec.names.indexOf(bone);
        return b < 0 || !viewport ? null : viewport.handleClientPoint(b, angle);
      },
      liveQuat: () => (liveRef.current ? Array.from(liveRef.current.quat) : null),
      boneEnds: () => (rig ? Array.from(rig.end) : null),
    };
    let raf = 0;
    let last = performance.now();
    let lastUi = 0;
    const loop = (now: number) => {
      raf = requestAnimationFrame(loop);
      playback.tick(Math.min((now - last) / 1000, 0.25));
      last = now;
      const frame = playback.frame();
      const tAbs = playback.start + playback.time;
      const tracks = tracksRef.current;
      for (let b = 0; b < B; b++) twist[b] = tracks[b]?.at(tAbs) ?? 0;
      const liveNow = liveRef.current;
      const clip = clipRef.current;
      const clipFrame = clip
        ? Math.min(
            Math.max(Math.round(clipTime(clip.timeMap, tAbs, playback.start) * clip.fps), 0),
            clip.frames - 1,
          )
        : 0;
      if (clipRig) clipRig.visible = Boolean(clip?.beside);
      if (clip?.beside && viewport && clip.frames > 0) {
        if (!clipRig) {
          clipRig = new Rig(spec, CLIP_BONE_COLOR);
          clipRig.position.set(0, CLIP_BESIDE_M, 0); // to the actor's left
          viewport.scene.add(clipRig);
        }
        clipRig.setPose(clip.quat, clipFrame, noTwist);
      }
      if (rig && viewport && clip && !clip.beside && !liveNow && clip.frames > 0) {
        rig.setPose(clip.quat, clipFrame, noTwist);
        viewport.updateHandles(noTwist);
        viewport.render();
      } else if (rig && viewport && (liveNow || frames.n > 0)) {
        if (liveNow) rig.setPose(liveNow.quat, 0, twist);
        else
          rig.setPose(
            solved.quat,
            frame,
            twist,
            (solved.reliability[frame] ?? 1) >= RELIABLE_THRESHOLD,
          );
        viewport.updateHandles(twist);
        viewport.render();
      } else viewport?.render();
      timeline.setTime(playback.time);
      timeline.draw();
      if (now - lastUi > 100) {
        lastUi = now;
        setClock({
          time: playback.time,
          playing: playback.playing,
          speed: playback.speed,
          twist: Array.from(twist),
        });
      }
    };
    raf = requestAnimationFrame(loop);
    return () => {
      cancelAnimationFrame(raf);
      clipRig?.dispose();
      timeline.dispose();
      viewport?.dispose();
      viewportRef.current = null;
      timelineRef.current = null;
      delete window.__accmocap;
    };
  }, [loaded, changeDoc]);

  // a live capture ends with the page
  useEffect(
    () => () => {
      void liveRef.current?.feed?.stop();
      liveRef.current = null;
    },
    [],
  );

  // 3. autosave (edit links only)
  useEffect(() => {
    if (!loaded || loaded.session.access !== 'edit') return;
    const saver = new Autosaver(token, loaded.session.etag, (state, message) =>
      setSave({ state, message }),
    );
    autosaverRef.current = saver;
    const flush = () => void saver.flush();
    window.addEventListener('pagehide', flush);
    return () => {
      window.removeEventListener('pagehide', flush);
      void saver.flush();
      saver.dispose();
      autosaverRef.current = null;
    };
  }, [loaded, token]);

  const startLive = async () => {
    const d = docRef.current;
    if (!d || !loaded) return;
    setLive('starting');
    try {
      const serials = d.sensor_serials;
      const ranges = await Promise.all(
        POSITIONS.map((p) =>
          serials[p] ? (rangeCalibration(serials[p]) as Promise<SensorRangeJson | null>) : null,
        ),
      );
      const bones = solveBones(d);
      const quat = new Float32Array(4 * bones.length);
      for (let b = 0; b < bones.length; b++) quat[4 * b + 3] = 1;
      // causal smoothing live (DESIGN.md section 2, item 5): no look-ahead
      const filters = Array.from({ length: 15 }, () => new LowpassLive(DEFAULT_CUTOFF_HZ, 60));
      const state: { feed: FrameFeed | null; quat: Float32Array } = { feed: null, quat };
      state.feed = await liveFeed(`live ${d.name || 'take'}`, ranges, (_t, v) => {
        for (let c = 0; c < 15; c++) v[c] = (filters[c] as LowpassLive).push(v[c] as number);
        bones.forEach((bone, b) => {
          if (bone.sensor < 0) return;
          const R = bone.R_limb_from_sensor;
          const x = v[3 * bone.sensor] as number;
          const y = v[3 * bone.sensor + 1] as number;
          const z = v[3 * bone.sensor + 2] as number;
          globalFromLimbQuaternion(
            (R[0] as number) * x + (R[1] as number) * y + (R[2] as number) * z,
            (R[3] as number) * x + (R[4] as number) * y + (R[5] as number) * z,
            (R[6] as number) * x + (R[7] as number) * y + (R[8] as number) * z,
            0,
            quat,
            4 * b,
          );
        });
      });
      liveRef.current = state;
      setLive('on');
    } catch (e) {
      setLive('off');
      setShare(`Live capture did not start: ${e instanceof Error ? e.message : String(e)}`);
    }
  };

  const stopLive = async () => {
    const state = liveRef.current;
    liveRef.current = null;
    setLive('off');
    const ref = await state?.feed?.stop();
    const d = docRef.current;
    if (ref && d) {
      // the take joins the session; make it the one to animate from the session's settings
      changeDoc(withTake(d, ref, 'motion'));
      setShare(`The live take was uploaded and added to this session (recording ${ref}).`);
    }
  };

  const makeViewLink = async () => {
    const r = await fetch(`/api/s/${encodeURIComponent(token)}/links`, {
      method: 'POST',
      headers: { 'Content-Type': 'application/json' },
      body: JSON.stringify({ access: 'view', label: 'shared from the session page' }),
    });
    const body = (await r.json()) as { token?: string; detail?: string };
    setShare(
      r.ok && body.token
        ? `${window.location.origin}/s/${body.token}`
        : (body.detail ?? `could not make a link (${r.status})`),
    );
  };

  const playback = playbackRef.current;
  const reliableShare = useMemo(
    () => (loaded ? 1 - Timeline.unreliableFraction(loaded.solved.reliability) : 1),
    [loaded],
  );

  if (error) {
    return (
      <section className="session">
        <p className="session__error" role="alert">
          {error}
        </p>
        <p>
          <Link to="/">Back to the start</Link>
        </p>
      </section>
    );
  }
  if (!loaded || !doc) {
    return (
      <section className="session" data-state="loading">
        <p role="status">{status}</p>
      </section>
    );
  }

  const names = loaded.spec.names;
  const saveText: Record<SaveState, string> = {
    saved: 'All changes saved',
    pending: 'Unsaved changes…',
    saving: 'Saving…',
    conflict: `Not saved: ${save.message}`,
    error: `Not saved yet (will retry): ${save.message}`,
  };

  return (
    <section className="session" data-state="ready" data-access={loaded.session.access}>
      <div className="session__bar">
        <h2 className="session__title">{doc.name || 'Untitled session'}</h2>
        {!editable && <span className="session__badge">View only</span>}
        {editable && (
          <span
            className={`session__save${save.state === 'conflict' ? ' session__save--conflict' : ''}`}
            data-save-state={save.state}
            role="status"
          >
            {saveText[save.state]}
          </span>
        )}
        {editable && (
          <button type="button" onClick={() => void makeViewLink()}>
            Make a view link
          </button>
        )}
        {editable && (
          <button
            type="button"
            disabled={live === 'starting'}
            onClick={() => void (live === 'on' ? stopLive() : startLive())}
          >
            {live === 'on' ? 'Stop live' : 'Live from the line-in'}
          </button>
        )}
        {doc.takes.length > 1 && (
          <label>
            Take{' '}
            <select
              aria-label="take to play"
              value={takeId ?? playedTake(doc) ?? ''}
              onChange={(e) => {
                const id = e.target.value;
                // an editor keeps the choice in the session; a viewer only looks
                if (editable) changeDoc({ ...doc, active_take: id });
                void autosaverRef.current?.flush().then(() => {
                  setLoaded(null);
                  setTakeId(id);
                });
                if (!editable) {
                  setLoaded(null);
                  setTakeId(id);
                }
              }}
            >
              {doc.takes.map(({ recording_id: id }) => (
                <option key={id} value={id}>
                  {takeNames[id] ?? id}
                </option>
              ))}
            </select>
          </label>
        )}
        {share && <span data-testid="share">{share}</span>}
        {save.state === 'conflict' && (
          <button type="button" onClick={() => window.location.reload()}>
            Reload the latest version
          </button>
        )}
      </div>
      <div className="session__body">
        <div>
          <div className="viewport" ref={viewportHost}>
            {glError && <p className="viewport__message">{glError}</p>}
          </div>
          <div className="transport">
            <button
              type="button"
              onClick={() => {
                playback.playing = !playback.playing;
                setClock((c) => ({ ...c, playing: playback.playing }));
              }}
            >
              {clock.playing ? 'Pause' : 'Play'}
            </button>
            <label>
              Speed{' '}
              <select
                value={clock.speed}
                onChange={(e) => {
                  playback.speed = Number(e.target.value);
                  setClock((c) => ({ ...c, speed: playback.speed }));
                }}
              >
                {SPEEDS.map((s) => (
                  <option key={s} value={s}>
                    {s}×
                  </option>
                ))}
              </select>
            </label>
            <span className="transport__time" data-testid="time">
              {formatTime(clock.time)} / {formatTime(playback.duration)}
            </span>
            <span title="frames whose |a| is within 0.15 g of 1 g">
              {Math.round(100 * reliableShare)} % of frames reliable
            </span>
          </div>
          <canvas
            className="timeline"
            ref={timelineCanvas}
            aria-label="Timeline: drag to scrub; red marks unreliable frames, green ticks twist keys"
          />
        </div>
        <aside className="panel">
          <h3>Twist about the vertical</h3>
          <p>
            {editable
              ? 'Drag a green ring in the view (or type an angle) to key the twist at the current time.'
              : 'Twist keys of this session.'}
          </p>
          {names.map((name, b) => {
            const keys = doc.twist_keys.filter((k) => k.bone === name).length;
            const deg = Math.round((clock.twist[b] ?? 0) * DEG);
            return (
              <div className="joint" key={name} data-joint={name}>
                <span className="joint__name">{name.replaceAll('_', ' ')}</span>
                <span data-testid={`keys-${name}`}>
                  {keys} {keys === 1 ? 'key' : 'keys'}
                </span>
                {editable ? (
                  <label>
                    <input
                      type="number"
                      step={5}
                      value={deg}
                      aria-label={`twist of ${name} in degrees`}
                      onChange={(e) => {
                        const v = Number(e.target.value);
                        if (Number.isFinite(v)) viewportRef.current?.onTwist?.(b, v / DEG);
                      }}
                    />
                    °
                  </label>
                ) : (
                  <span data-testid={`twist-${name}`}>{deg}°</span>
                )}
                {editable && keys > 0 && (
                  <button
                    type="button"
                    onClick={() => {
                      const d = docRef.current;
                      if (d) changeDoc(withoutTwistKeys(d, name));
                    }}
                  >
                    Clear keys
                  </button>
                )}
              </div>
            );
          })}
          <CalibrationPanel doc={doc} editable={editable} onChange={changeDoc} />
          <ExportPanel
            token={token}
            take={takeId ?? playedTake(doc)}
            durationS={playback.duration}
          />
          <ClipPanel
            token={token}
            doc={doc}
            editable={editable}
            bones={names}
            onChange={changeDoc}
            onPlay={onPlayClip}
            onReload={async () => {
              await autosaverRef.current?.flush();
              setReload((r) => r + 1);
            }}
          />
        </aside>
      </div>
    </section>
  );
}
