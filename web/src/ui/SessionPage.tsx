/**
 * A session at /s/:token: the rig driven by the take's frames, played back with a timeline, the
 * twist handles (edit links only) and autosave with If-Match (a conflict is shown, never
 * overwritten). A view link opens the same page read-only: no handles, no edits. The page only
 * wires: the player (scene/SessionPlayer.ts) plays, session/ opens, solves and edits.
 */
import { useCallback, useEffect, useMemo, useRef, useState } from 'react';
import { Link, useParams } from 'react-router-dom';
import { createViewLink, setRecordingBoard, type BoardPublic } from '../api/client';
import { TwistTrack } from '../mocap/twist';
import type { Playback } from '../scene/Playback';
import { SessionPlayer, type PlayerClock } from '../scene/SessionPlayer';
import { Timeline } from '../scene/Timeline';
import type { Viewport } from '../scene/Viewport';
import {
  keysOf,
  playedTake,
  solveBones,
  withTake,
  withTwistKey,
  withoutTwistKeys,
} from '../session/document';
import { startLiveTake, type LiveTake } from '../session/liveTake';
import { reliabilityText } from '../session/takeReport';
import { openTake, takeNames as readTakeNames, type OpenedTake } from '../session/openTake';
import { currentBoardId } from '../session/boards';
import { BoardChooser } from './BoardChooser';
import { CalibrationPanel } from './CalibrationPanel';
import { ClipPanel, type ClipPlayback } from './ClipPanel';
import { ExportPanel } from './ExportPanel';
import { EditorComments } from './EditorComments';
import { PeakTimelinePanel } from './PeakTimelinePanel';
import { ReviewPage } from './ReviewPage';
import { SaveStatus } from './SaveStatus';
import { withoutTake } from '../session/takes';
import { TakesPanel } from './TakesPanel';
import { TwistPanel } from './TwistPanel';
import { useSessionDocument } from './useSessionDocument';
import { Button, Select } from './kit/kit';
import { formatTime, heightsText } from './numbers';
import './session.css';

const DEG = 180 / Math.PI;
const SPEEDS = [0.25, 0.5, 1, 2, 4];
const STOPPED: PlayerClock = { time: 0, playing: false, speed: 1, twist: [], heights: null };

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
      /** The clip playing beside the take: its bone ends, and the clip time it shows. */
      clipEnds?(): number[] | null;
      clipSourceS?(): number | null;
    };
  }
}

export function SessionPage() {
  const { token = '' } = useParams();
  const [opened, setOpened] = useState<OpenedTake | null>(null);
  const [status, setStatus] = useState('Opening the session…');
  const [error, setError] = useState<string | null>(null);
  const [clock, setClock] = useState<PlayerClock>(STOPPED);
  const [player, setPlayer] = useState<SessionPlayer | null>(null);
  /** The recording played back: the session's take unless the viewer picked another. */
  const [takeId, setTakeId] = useState<string | null>(null);
  const [reopen, setReopen] = useState(0); // bumped to open the take again after a fix
  const [fixError, setFixError] = useState<string | null>(null);
  const [names, setNames] = useState<Record<string, string>>({});
  const [boards, setBoards] = useState<BoardPublic[]>([]);
  const [takesListed, setTakesListed] = useState(0); // bumped: the Takes panel reads its list
  const [live, setLive] = useState<'off' | 'starting' | 'on'>('off');
  const liveRef = useRef<LiveTake | null>(null);
  const [share, setShare] = useState<string | null>(null);
  /** The clip played instead of (or beside) the take, or null (ClipPanel). */
  const clipRef = useRef<ClipPlayback | null>(null);
  const playerRef = useRef<SessionPlayer | null>(null);
  /** The clip being retimed on the peak timeline: it plays beside the take, first. */
  const retimeRef = useRef<ClipPlayback | null>(null);
  const onPlayClip = useCallback((c: ClipPlayback | null) => {
    clipRef.current = c;
    if (playerRef.current) playerRef.current.clip = retimeRef.current ?? c;
  }, []);
  const onPlayRetimed = useCallback((c: ClipPlayback | null) => {
    retimeRef.current = c;
    if (playerRef.current) playerRef.current.clip = c ?? clipRef.current;
  }, []);
  const viewportHost = useRef<HTMLDivElement>(null);
  const timelineCanvas = useRef<HTMLCanvasElement>(null);
  const { doc, docRef, save, change, flush } = useSessionDocument(token, opened?.session ?? null);
  const editable = opened?.session.access === 'edit';
  const shown = Boolean(opened && doc);

  // 1. open the session and its take (decoded, solved)
  useEffect(() => {
    const abort = new AbortController();
    openTake(token, takeId, setStatus, abort.signal).then(
      (o) => {
        if (abort.signal.aborted) return;
        setOpened(o);
        void readTakeNames(o.session.document.takes.map((t) => t.recording_id)).then(setNames);
      },
      (e: unknown) => {
        if (!abort.signal.aborted) setError(e instanceof Error ? e.message : String(e));
      },
    );
    return () => abort.abort();
  }, [token, takeId, reopen]);

  // 2. the player: viewport, timeline, playback, the loop
  useEffect(() => {
    // the view's elements exist once the document is there too (the page renders them then)
    if (!opened || !shown || !viewportHost.current || !timelineCanvas.current) return;
    const p = new SessionPlayer(
      viewportHost.current,
      timelineCanvas.current,
      {
        t: opened.frames.t,
        solved: opened.solved,
        spec: opened.spec,
        hasSensor: solveBones(opened.session.document).map((b) => b.sensor >= 0),
      },
      opened.session.access === 'edit',
    );
    p.onClock = setClock;
    p.onTwist = (b, theta) => {
      const d = docRef.current;
      if (d) change(withTwistKey(d, opened.spec.names[b] as string, p.timeS, theta));
    };
    p.livePose = liveRef.current?.quat ?? null;
    p.clip = retimeRef.current ?? clipRef.current;
    p.start();
    playerRef.current = p;
    setPlayer(p);
    window.__accmocap = {
      viewport: p.viewport,
      playback: p.playback,
      handlePoint: (bone, angle) => p.handlePoint(bone, angle),
      liveQuat: () => (liveRef.current ? Array.from(liveRef.current.quat) : null),
      boneEnds: () => p.boneEnds(),
      clipEnds: () => p.clipBoneEnds(),
      clipSourceS: () => p.clipSourceS,
    };
    return () => {
      playerRef.current = null;
      p.dispose();
      setPlayer(null);
      delete window.__accmocap;
    };
  }, [opened, shown, change, docRef]);

  // twist tracks follow the document
  useEffect(() => {
    if (!doc || !player || !opened) return;
    player.setTwist(
      opened.spec.names.map((name) => new TwistTrack(keysOf(doc, name))),
      doc.twist_keys.map((k) => k.t_s),
    );
  }, [doc, player, opened]);

  // a live capture ends with the page
  useEffect(
    () => () => {
      void liveRef.current?.feed.stop();
      liveRef.current = null;
    },
    [],
  );

  const startLive = async () => {
    const d = docRef.current;
    if (!d) return;
    setLive('starting');
    try {
      const board = boards.find((b) => b.id === d.board) ?? null;
      const take = await startLiveTake(d, board, editable ? token : null);
      liveRef.current = take;
      if (player) player.livePose = take.quat;
      setLive('on');
    } catch (e) {
      setLive('off');
      setShare(`Live capture did not start: ${e instanceof Error ? e.message : String(e)}`);
    }
  };

  const stopLive = async () => {
    const take = liveRef.current;
    liveRef.current = null;
    if (player) player.livePose = null;
    setLive('off');
    const ref = await take?.feed.stop();
    const d = docRef.current;
    if (ref && d) {
      change(withTake(d, ref, 'motion'));
      setShare(`The live take was uploaded and added to this session (recording ${ref}).`);
    }
  };

  const makeViewLink = async () => {
    try {
      const link = await createViewLink(token, 'shared from the session page');
      setShare(`${window.location.origin}/s/${link.token}`);
    } catch (e) {
      setShare(e instanceof Error ? e.message : String(e));
    }
  };

  /** Out of the session (the recording stays in the workspace); the page opens the next take. */
  const removeTake = (id: string | null) => {
    const d = docRef.current;
    if (!id || !d) return;
    change(withoutTake(d, id));
    void flush().then(() => {
      setOpened(null);
      setTakeId(null);
      setReopen((k) => k + 1);
    });
  };

  const playTake = (id: string) => {
    // an editor keeps the choice in the session; a viewer only looks
    if (editable && doc) change({ ...doc, active_take: id });
    void flush().then(() => {
      setOpened(null);
      setTakeId(id);
    });
  };

  /** The board a take without serials is offered (one click): the session's, else the one
   *  this browser last chose. */
  const fixBoard =
    boards.find((b) => b.id === doc?.board) ??
    boards.find((b) => b.id === currentBoardId()) ??
    null;
  /** The one-click fix for a take without serials: "Use board X" (the session's board, which
   *  every take added here inherits). */
  const applyBoard = async (board: BoardPublic) => {
    const id = opened?.takeId;
    const d = docRef.current;
    if (!id || !d) return;
    setFixError(null);
    try {
      await setRecordingBoard(id, board.id, token); // the session's workspace, by its link
      if (d.board !== board.id) change({ ...d, board: board.id });
      await flush();
      setOpened(null);
      setReopen((k) => k + 1);
    } catch (e) {
      setFixError(e instanceof Error ? e.message : String(e));
    }
  };
  /** The session's board chosen: saved, so the takes without one get it; a take that could
   *  not be shown for want of serials is opened again. */
  const chooseSessionBoard = (id: string | null) => {
    const d = docRef.current;
    if (!d) return;
    change({ ...d, board: id });
    void flush().then(() => {
      setTakesListed((k) => k + 1); // the takes without a board were given it
      if (id && opened?.blocked && /no serial/.test(opened.blocked)) {
        setOpened(null);
        setReopen((k) => k + 1);
      }
    });
  };

  const reviewBones = useMemo(() => (opened ? solveBones(opened.session.document) : []), [opened]);
  const reliableShare = useMemo(
    () => (opened ? 1 - Timeline.unreliableFraction(opened.solved.reliability) : 1),
    [opened],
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
  if (!opened || !doc) {
    return (
      <section className="session" data-state="loading">
        <p role="status">{status}</p>
      </section>
    );
  }

  if (opened.session.access === 'view') {
    return (
      <ReviewPage
        token={token}
        doc={opened.session.document}
        frames={opened.frames}
        solved={opened.solved}
        spec={opened.spec}
        bones={reviewBones}
        progressive={opened.progressive}
      />
    );
  }

  const playback = player?.playback;
  const setTwistDeg = (name: string, deg: number) => {
    const d = docRef.current;
    if (d && player && Number.isFinite(deg)) change(withTwistKey(d, name, player.timeS, deg / DEG));
  };

  return (
    <section className="session" data-state="ready" data-access={opened.session.access}>
      <div className="session__bar">
        <h2 className="session__title">{doc.name || 'Untitled session'}</h2>
        {!editable && <span className="session__badge">View only</span>}
        {editable && <SaveStatus state={save.state} message={save.message} />}
        {editable && (
          <BoardChooser
            value={doc.board ?? null}
            onChange={(id) => chooseSessionBoard(id)}
            onBoards={setBoards}
            editToken={token}
            hint="Every take of this session is given this board's sensors."
          />
        )}
        {editable && <Button onClick={() => void makeViewLink()}>Make a view link</Button>}
        {editable && (
          <Button
            disabled={live === 'starting'}
            onClick={() => void (live === 'on' ? stopLive() : startLive())}
          >
            {live === 'on' ? 'Stop live' : 'Live from the line-in'}
          </Button>
        )}
        {doc.takes.length > 1 && (
          <Select
            label="Take"
            aria-label="take to play"
            value={takeId ?? playedTake(doc) ?? ''}
            onChange={(e) => playTake(e.target.value)}
            options={doc.takes.map(({ recording_id: id }) => ({
              value: id,
              label: names[id] ?? id,
            }))}
          />
        )}
        {share && <span data-testid="share">{share}</span>}
        {save.state === 'conflict' && (
          <Button onClick={() => window.location.reload()}>Reload the latest version</Button>
        )}
      </div>
      {opened.blocked && (
        <div className="panel" data-testid="take-blocked">
          <p className="session__error" role="alert">
            {/could not be decoded/.test(opened.blocked)
              ? `This take cannot be shown: ${opened.blocked}`
              : `This take cannot be shown yet: ${opened.blocked}`}
            {/[.?!]$/.test(opened.blocked) ? '' : '.'}
          </p>
          {editable && /no serial/.test(opened.blocked) && fixBoard ? (
            <Button variant="primary" onClick={() => void applyBoard(fixBoard)}>
              Use board {fixBoard.name} for this take
            </Button>
          ) : editable && /no serial/.test(opened.blocked) ? (
            <p>Choose the board it was recorded with under “Board” above (or make a new one).</p>
          ) : editable && /could not be decoded/.test(opened.blocked) ? (
            <Button onClick={() => removeTake(opened.takeId)}>
              Remove this take from the session
            </Button>
          ) : (
            editable && (
              <Link to={`/s/${token}/calibrate`}>
                Set the sensors' serials and ranges in the wizard
              </Link>
            )
          )}
          {fixError && (
            <p className="session__error" role="alert">
              {fixError}
            </p>
          )}
        </div>
      )}
      <div className="session__body">
        <div>
          <div className="viewport" ref={viewportHost}>
            {player?.glError && <p className="viewport__message">{player.glError}</p>}
          </div>
          <div className="transport">
            <Button
              onClick={() => {
                if (!playback) return;
                playback.playing = !playback.playing;
                setClock((c) => ({ ...c, playing: playback.playing }));
              }}
            >
              {clock.playing ? 'Pause' : 'Play'}
            </Button>
            <Select
              label="Speed"
              hideLabel
              value={String(clock.speed)}
              onChange={(e) => {
                if (!playback) return;
                playback.speed = Number(e.target.value);
                setClock((c) => ({ ...c, speed: playback.speed }));
              }}
              options={SPEEDS.map((s) => ({ value: String(s), label: `${s}×` }))}
            />
            <span className="transport__time" data-testid="time">
              {formatTime(clock.time)} / {formatTime(playback?.duration ?? 0)}
            </span>
            {clock.heights && (
              <span
                className="transport__heights muted small"
                data-testid="heights"
                data-lowest-m={clock.heights.lowestM.toFixed(3)}
                title={
                  opened.spec.ground
                    ? 'Feet on the ground: the root is raised or lowered so the lowest joint touches the grid (switch it in the wizard’s skeleton)'
                    : 'The root stays where the skeleton puts it (feet on the ground is off)'
                }
              >
                {heightsText(clock.heights, Boolean(opened.spec.ground))}
              </span>
            )}
          </div>
          <canvas
            className="timeline"
            ref={timelineCanvas}
            aria-label="Timeline: drag to scrub; red marks unreliable frames, green ticks twist keys"
          />
          {opened.frames.n > 0 && (
            <p className="session__hint" data-testid="reliability">
              {reliabilityText(opened.report, reliableShare)}
            </p>
          )}
          <PeakTimelinePanel
            token={token}
            doc={doc}
            docRef={docRef}
            editable={editable}
            takeId={opened.takeId}
            frames={opened.frames}
            spec={opened.spec}
            timeS={clock.time}
            onChange={change}
            onPlay={onPlayRetimed}
          />
          {opened.report.posture.map(({ bone, problem }) => (
            <p className="session__error" role="alert" key={bone} data-testid={`posture-${bone}`}>
              Calibration refused: {problem}.{' '}
              {editable && <Link to={`/s/${token}/calibrate`}>Calibrate it again</Link>}
            </p>
          ))}
        </div>
        <aside className="panel">
          <TwistPanel
            names={opened.spec.names}
            doc={doc}
            twistRad={clock.twist}
            editable={editable}
            onTwistDeg={setTwistDeg}
            onClear={(name) => {
              const d = docRef.current;
              if (d) change(withoutTwistKeys(d, name));
            }}
          />
          {editable && (
            <TakesPanel
              token={token}
              doc={doc}
              names={names}
              playing={opened.takeId}
              boards={boards}
              listed={takesListed}
              onChange={change}
              onPlay={playTake}
              onBoardSet={(id) => {
                if (id !== opened.takeId) return;
                // the take played knows other serials now: opened again with them
                void flush().then(() => {
                  setOpened(null);
                  setReopen((k) => k + 1);
                });
              }}
            />
          )}
          <CalibrationPanel doc={doc} editable={editable} />
          <ExportPanel
            token={token}
            take={takeId ?? playedTake(doc)}
            durationS={player?.playback.duration ?? 0}
          />
          <ClipPanel
            token={token}
            doc={doc}
            editable={editable}
            bones={opened.spec.names}
            onChange={change}
            onPlay={onPlayClip}
            onReload={async () => {
              await flush();
              setReopen((r) => r + 1); // the server changed the document
            }}
          />
          <EditorComments
            token={token}
            initial={doc.comments}
            t0={playback?.start ?? 0}
            onSeek={(t) => playback?.seek(t - (playback?.start ?? 0))}
          />
        </aside>
      </div>
    </section>
  );
}
