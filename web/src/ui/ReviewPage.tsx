/**
 * A view link opens as a review page, touch first (issue 15): the mannequin fills the screen,
 * one large play/pause, a timeline to scrub with reliability and comment pins (drag its top band
 * to loop a range), frame steps, speed, front/side/top views, follow, fullscreen, and
 * timestamped comments anyone with the link can leave. Nothing here edits the session.
 */
import { useEffect, useMemo, useRef, useState, type FormEvent } from 'react';
import type { SolveBone, Solved } from '../mocap/solve';
import { TwistTrack } from '../mocap/twist';
import { ReviewPlayer, type ReviewClock } from '../scene/ReviewPlayer';
import type { RigSpec } from '../scene/Rig';
import { addComment, byTime, listComments, sameComments, type Comment } from '../session/comments';
import { keysOf, type SessionDoc } from '../session/document';
import type { Frames } from '../session/framesBinary';
import type { ProgressiveTake } from '../session/progressiveFrames';
import { CommentList } from './CommentList';
import { Button, Input, SegmentedControl, StatusLine } from './kit/kit';
import { formatTime } from './numbers';
import './review.css';

const SPEEDS = [
  { value: 0.25, label: '¼×' },
  { value: 0.5, label: '½×' },
  { value: 1, label: '1×' },
  { value: 2, label: '2×' },
] as const;

/** A ref for a time text the player writes: filled with the time now when it mounts. */
function showTime(
  ref: { current: HTMLSpanElement | null },
  player: { current: ReviewPlayer | null },
  withDuration: boolean,
) {
  return (el: HTMLSpanElement | null) => {
    ref.current = el;
    const p = player.current;
    if (el && p && !el.textContent) {
      const now = formatTime(p.playback.time);
      el.textContent = withDuration ? `${now} / ${formatTime(p.playback.duration)}` : now;
    }
  };
}

export interface ReviewPageProps {
  token: string;
  doc: SessionDoc;
  frames: Frames;
  solved: Solved;
  spec: RigSpec;
  bones: SolveBone[];
  /** The take still loading behind the first seconds (view links), or null. */
  progressive?: ProgressiveTake | null;
}

export const FRAMES_COMPLETE_MARK = 'accmocap:frames-complete';

declare global {
  interface Window {
    /** For browser tests and the benchmark: the review page's player. */
    __review?: ReviewPlayer;
  }
}

export function ReviewPage({
  token,
  doc,
  frames,
  solved,
  spec,
  bones,
  progressive = null,
}: ReviewPageProps) {
  const root = useRef<HTMLElement>(null);
  const host = useRef<HTMLDivElement>(null);
  const canvas = useRef<HTMLCanvasElement>(null);
  const playerRef = useRef<ReviewPlayer | null>(null);
  const [clock, setClock] = useState<ReviewClock>({
    time: 0,
    frame: 0,
    playing: false,
    speed: 1,
    loop: null,
    follow: true,
    resolution: 1,
    renderer: 'main',
  });
  const [glError, setGlError] = useState<string | null>(null);
  const [view, setView] = useState<'front' | 'side' | 'top' | 'free'>('free');
  const [sensors, setSensors] = useState<'off' | 'sensors' | 'gravity'>('off');
  const [comments, setComments] = useState<Comment[]>(doc.comments ?? []);
  const [showComments, setShowComments] = useState(() => window.innerWidth >= 1000);
  const [text, setText] = useState('');
  const [author, setAuthor] = useState(() => localStorage.getItem('accmocap.author') ?? '');
  const [note, setNote] = useState<{ tone: 'ok' | 'problem'; text: string } | null>(null);
  const [full, setFull] = useState(false);
  const [loading, setLoading] = useState<{ loaded: number; error: string | null } | null>(null);
  // written by the player ten times a second, not rendered by React (no re-render per frame)
  const timeText = useRef<HTMLSpanElement>(null);
  const commentAt = useRef<HTMLSpanElement>(null);

  const t0 = frames.n ? (frames.t[0] as number) : 0;
  const duration = frames.n > 1 ? (frames.t[frames.n - 1] as number) - t0 : 0;

  useEffect(() => {
    if (!host.current || !canvas.current) return;
    const player = new ReviewPlayer(host.current, canvas.current, {
      t: frames.t,
      columns: frames.columns,
      solved,
      spec,
      bones,
      loaded: progressive?.loaded,
      // `?render=main` draws on the main thread (to compare with the worker; the readout says)
      worker: new URLSearchParams(window.location.search).get('render') !== 'main',
    });
    player.setTwist(spec.names.map((name) => new TwistTrack(keysOf(doc, name))));
    player.onClock = setClock;
    player.announce(); // the state from the start (where the view is drawn, among others)
    const d = formatTime(player.playback.duration);
    player.onTime = (time) => {
      const text = formatTime(time);
      if (timeText.current) timeText.current.textContent = `${text} / ${d}`;
      if (commentAt.current) commentAt.current.textContent = text;
      const c = canvas.current;
      if (c) {
        c.setAttribute('aria-valuenow', String(Math.round(time * 100) / 100));
        c.setAttribute('aria-valuetext', text);
      }
    };
    if (progressive && progressive.loaded < frames.n) {
      setLoading({ loaded: progressive.loaded, error: null });
      progressive.onProgress = (loaded) => {
        player.setLoaded(loaded);
        setLoading(loaded >= frames.n ? null : { loaded, error: null });
        if (loaded >= frames.n) performance.mark(FRAMES_COMPLETE_MARK);
      };
      progressive.onError = (message) =>
        setLoading((l) => ({ loaded: l?.loaded ?? 0, error: message }));
      // it may have moved on while the page was being built
      player.setLoaded(progressive.loaded);
    }
    setGlError(player.glError);
    playerRef.current = player;
    window.__review = player;
    window.__accmocap = {
      viewport: player.viewport,
      playback: player.playback,
      handlePoint: () => null, // no twist handles on a review page
      liveQuat: () => null,
      boneEnds: () => null,
    };
    player.start();
    return () => {
      if (progressive) {
        progressive.onProgress = null;
        progressive.onError = null;
      }
      player.dispose();
      playerRef.current = null;
      delete window.__review;
      delete window.__accmocap;
    };
  }, [frames, solved, spec, bones, doc, progressive]);

  useEffect(() => {
    playerRef.current?.setComments(comments.map((c) => c.t_s));
  }, [comments]);

  // the newest comments (others may be commenting too), now and every 20 s
  useEffect(() => {
    let live = true;
    const load = () =>
      listComments(token).then(
        (items) => live && setComments((had) => (sameComments(had, items) ? had : items)),
        () => undefined,
      );
    void load();
    const id = window.setInterval(load, 20_000);
    return () => {
      live = false;
      window.clearInterval(id);
    };
  }, [token]);

  useEffect(() => {
    const onChange = () => setFull(Boolean(document.fullscreenElement));
    document.addEventListener('fullscreenchange', onChange);
    return () => document.removeEventListener('fullscreenchange', onChange);
  }, []);

  // keyboard: space plays, arrows step (not while typing)
  useEffect(() => {
    const onKey = (e: KeyboardEvent) => {
      const el = e.target as HTMLElement | null;
      if (
        el &&
        (el.closest('input, textarea, select, [role="radiogroup"]') || el.isContentEditable)
      )
        return;
      const p = playerRef.current;
      if (!p) return;
      if (e.key === ' ' && !(el instanceof HTMLButtonElement)) {
        e.preventDefault();
        p.toggle();
      } else if (e.key === 'ArrowRight' && el === canvas.current) p.step(1);
      else if (e.key === 'ArrowLeft' && el === canvas.current) p.step(-1);
    };
    window.addEventListener('keydown', onKey);
    return () => window.removeEventListener('keydown', onKey);
  }, []);

  const sorted = useMemo(() => byTime(comments), [comments]);

  const toggleFullscreen = async () => {
    const el = root.current;
    if (!el) return;
    try {
      if (document.fullscreenElement) await document.exitFullscreen();
      else if (el.requestFullscreen) await el.requestFullscreen();
      else setFull((f) => !f); // no Fullscreen API (iPhone): fill the window instead
    } catch {
      setFull((f) => !f);
    }
  };

  const submit = async (e: FormEvent) => {
    e.preventDefault();
    const p = playerRef.current;
    const body = text.trim();
    if (!body || !p) return;
    const name = author.trim();
    localStorage.setItem('accmocap.author', name);
    try {
      const c = await addComment(token, { t_s: p.timeS, text: body, author: name || null });
      setComments((list) => [...list, c]);
      setText('');
      setNote({ tone: 'ok', text: `Comment left at ${formatTime(c.t_s - t0)}.` });
    } catch (err) {
      setNote({
        tone: 'problem',
        text: `The comment was not saved: ${err instanceof Error ? err.message : String(err)}`,
      });
    }
  };

  const p = playerRef.current;
  return (
    <section
      ref={root}
      className={`review${full ? ' review--full' : ''}${showComments ? ' review--comments' : ''}`}
      data-state="ready"
      data-access="view"
    >
      <div className="review__bar">
        <h2 className="review__title">{doc.name || 'Untitled session'}</h2>
        <span className="review__badge">View only</span>
        <div className="review__bar-actions">
          <Button
            pressed={showComments}
            onClick={() => setShowComments((s) => !s)}
            aria-label={`Comments (${comments.length})`}
          >
            Comments <span className="review__count">{comments.length}</span>
          </Button>
          <Button onClick={() => void toggleFullscreen()} pressed={full}>
            {full ? 'Exit fullscreen' : 'Fullscreen'}
          </Button>
        </div>
      </div>
      <div className="review__stage">
        <div className="review__viewport" ref={host}>
          {glError && <p className="viewport__message">{glError}</p>}
          <div className="review__overlay">
            <SegmentedControl
              label="View"
              value={view}
              options={[
                { value: 'front', label: 'Front' },
                { value: 'side', label: 'Side' },
                { value: 'top', label: 'Top' },
              ]}
              onChange={(v) => {
                setView(v);
                if (v !== 'free') p?.view(v);
              }}
            />
            <Button pressed={clock.follow} onClick={() => p?.setFollow(!clock.follow)}>
              Follow
            </Button>
            <SegmentedControl
              label="Sensors"
              value={sensors}
              options={[
                { value: 'off', label: 'Figure' },
                { value: 'sensors', label: 'Sensors' },
                { value: 'gravity', label: 'Gravity', title: 'each sensor’s measured gravity' },
              ]}
              onChange={(v) => {
                setSensors(v);
                p?.showSensors(v !== 'off', v === 'gravity');
              }}
            />
            {clock.resolution < 1 && (
              <span
                className="review__resolution"
                title="The 3D view draws fewer pixels while frames run late, and more when they keep time"
              >
                Resolution {Math.round(100 * clock.resolution)} %
              </span>
            )}
            <span
              className="review__resolution review__renderer"
              data-testid="renderer"
              title="Where the 3D view is drawn: in a worker (the page stays smooth while it draws) or on the page's main thread"
            >
              {clock.renderer}
            </span>
          </div>
        </div>
        {showComments && (
          <aside className="review__comments" aria-label="Comments">
            <form className="review__form" onSubmit={(e) => void submit(e)}>
              <Input
                label="Comment"
                value={text}
                maxLength={2000}
                placeholder="What do you see here?"
                onFocus={() => {
                  if (p?.playback.playing) p.toggle(); // hold the frame while typing
                }}
                onChange={(e) => setText(e.target.value)}
              />
              <div className="review__form-row">
                <Input
                  label="Your name (optional)"
                  value={author}
                  maxLength={255}
                  autoComplete="name"
                  onChange={(e) => setAuthor(e.target.value)}
                />
                <Button type="submit" variant="primary" disabled={!text.trim()}>
                  Comment at <span ref={showTime(commentAt, playerRef, false)} />
                </Button>
              </div>
              {note && <StatusLine tone={note.tone}>{note.text}</StatusLine>}
            </form>
            <CommentList
              comments={sorted}
              t0={t0}
              onSeek={(t) => {
                const player = playerRef.current;
                if (!player) return;
                player.playback.playing = false;
                player.playback.seek(t - t0);
                player.update(0);
              }}
            />
          </aside>
        )}
      </div>
      <div className="review__transport">
        <canvas
          ref={canvas}
          className="review__timeline"
          tabIndex={0}
          role="slider"
          aria-label="Timeline: drag to scrub; drag the top band to loop a range"
          aria-valuemin={0}
          aria-valuemax={Math.round(duration * 100) / 100}
        />
        <div className="review__controls">
          <Button aria-label="Previous frame" onClick={() => p?.step(-1)}>
            ◀︎❙
          </Button>
          <Button
            variant="primary"
            size="lg"
            className="review__play"
            aria-label={clock.playing ? 'Pause' : 'Play'}
            onClick={() => p?.toggle()}
          >
            {clock.playing ? '❚❚' : '▶︎'}
          </Button>
          <Button aria-label="Next frame" onClick={() => p?.step(1)}>
            ❙▶︎
          </Button>
          <span
            className="review__time"
            data-testid="time"
            ref={showTime(timeText, playerRef, true)}
          />
          <SegmentedControl
            label="Speed"
            value={clock.speed as (typeof SPEEDS)[number]['value']}
            options={SPEEDS}
            onChange={(s) => p?.setSpeed(s)}
          />
          {loading && (
            <StatusLine tone={loading.error ? 'problem' : 'info'}>
              {loading.error ??
                `Loading frames: ${Math.round((100 * loading.loaded) / Math.max(frames.n, 1))} %`}
            </StatusLine>
          )}
          {clock.loop ? (
            <Button onClick={() => p?.setLoop(null)} data-testid="loop">
              Loop {formatTime(clock.loop.a)}–{formatTime(clock.loop.b)} ✕
            </Button>
          ) : (
            <span className="review__hint">Drag the top band to loop</span>
          )}
        </div>
      </div>
    </section>
  );
}
