/**
 * The calibration wizard at /s/:token/calibrate (issue 6, DESIGN.md section 2 items 1-2):
 * the rig (template, bone lengths, root), the assignment of the five sensors to bones (wiggle a
 * limb: the app names the sensor that moves), the range calibration of each sensor (a live or
 * uploaded sweep, stored per sensor serial on the server) and the mounting calibration chain by
 * chain: each pose is taken by itself once the chain is still for a second, several sensors at
 * once; the quality is shown and a bad pose is asked for again. Everything is stored in the
 * session (autosaved with If-Match).
 */
import { useCallback, useEffect, useRef, useState } from 'react';
import { Link, useNavigate, useParams } from 'react-router-dom';
import {
  computeSensorRange,
  holdsSessionWorkspace,
  loadSession,
  sensorRange,
  sessionWorkspaceRecordings,
  setRecordingBoard,
  waitDecoded,
  type BoardPublic,
  type LoadedSession,
  type RecordingPublic,
} from '../api/client';
import { sessionUploadsEndpoint } from '../capture/liveUpload';
import { boardSweeps, groupSweeps } from '../session/boards';
import { BoardChooser } from './BoardChooser';
import { SweepUpload } from './SweepUpload';
import { Coverage } from '../mocap/coverage';
import type { MountingCalibration } from '../mocap/mounting';
import { MountingWizard, posePrompts, type WizardStage } from '../mocap/mountingWizard';
import type { SensorRangeJson } from '../mocap/rangeCal';
import type { StillState } from '../mocap/stillness';
import { chainsOf } from '../mocap/rigChains';
import { WiggleDetector } from '../mocap/wiggle';
import {
  POSITIONS,
  mountingQualityText,
  playedTake,
  takeWithRole,
  templateRig,
  withMountings,
  withSerial,
  withTake,
  type Position,
  type RigBone,
  type SensorSerials,
  type SessionDoc,
} from '../session/document';
import { liveFeed, recordingFeed, type FrameFeed } from '../session/frameFeed';
import { takeNames } from '../session/openTake';
import { CoverageDots } from './CoverageDots';
import { SaveStatus } from './SaveStatus';
import { significant } from './numbers';
import { SkeletonPanel } from './SkeletonPanel';
import { useSessionDocument } from './useSessionDocument';
import { NOMINAL_CYCLE_HZ } from '../dsp/signal';
import { Button } from './kit/kit';
import './session.css';

/** What one chain's wizard last said (the page re-renders on each frame it takes). */
interface ChainStep {
  stage: WizardStage;
  message: string;
  progress: number; // 0..1 through the still second
  still: StillState;
}

/** A session made without a skeleton starts with the upper body. */
const withRig = (d: SessionDoc): SessionDoc =>
  d.rig ? d : { ...d, rig: templateRig('upper_body') };

export function CalibratePage() {
  const { token = '' } = useParams();
  const [session, setSession] = useState<LoadedSession | null>(null);
  const [error, setError] = useState<string | null>(null);
  const [source, setSource] = useState<string>('');
  const [recordings, setRecordings] = useState<{ id: string; name: string }[]>([]);
  /** The browser's own workspace is the session's: the board's sweeps of other sessions are
   *  reachable. Opened through an edit link alone, only the session's takes are. */
  const [holdsWorkspace, setHoldsWorkspace] = useState(false);
  const [feed, setFeed] = useState<FrameFeed | null>(null);
  const [moving, setMoving] = useState(-1);
  /** Per chain being calibrated (its index): what its wizard last said, and its stillness. */
  const [steps, setSteps] = useState<Record<number, ChainStep>>({});
  /** Errors shown beside the control that caused them: 'source', 'range:s1', 'chain:0'. */
  const [errorAt, setErrorAt] = useState<{ where: string; text: string } | null>(null);
  const errorText = (e: unknown) => (e instanceof Error ? e.message : String(e));
  const errorFor = (where: string) =>
    errorAt?.where === where ? (
      <p className="session__error" role="alert" data-error-for={where}>
        {errorAt.text}{' '}
        {/no serial/.test(errorAt.text) && source !== 'live' && board && (
          <Button onClick={() => void giveSourceBoard(board)}>
            Use board {board.name} for this recording
          </Button>
        )}
      </p>
    ) : null;
  /** The one-click fix for a recording without serials: the session's board. */
  const giveSourceBoard = async (b: BoardPublic) => {
    try {
      await setRecordingBoard(source, b.id, token); // the session's workspace, by its link
      setErrorAt(null);
    } catch (e) {
      setErrorAt({ where: 'source', text: errorText(e) });
    }
  };
  const [results, setResults] = useState<Record<string, MountingCalibration>>({});
  const [ranges, setRanges] = useState<Record<string, SensorRangeJson | null>>({});
  const [coverage, setCoverage] = useState<number[]>([0, 0, 0, 0, 0]);
  const { doc, docRef, save, change, flush } = useSessionDocument(token, session, withRig);
  const navigate = useNavigate();
  /** To the session page once the last edit is stored (it reads the session afresh). */
  const toSession = (e: { preventDefault(): void }) => {
    e.preventDefault();
    void flush().finally(() => navigate(`/s/${token}`));
  };
  const wiggle = useRef(new WiggleDetector());
  /** The running wizards, by chain index: one chain, or every chain of a take at once. */
  const wizards = useRef(new Map<number, MountingWizard>());
  const coverageRef = useRef(POSITIONS.map(() => new Coverage()));

  useEffect(() => {
    loadSession(token).then(
      async (s) => {
        if (s.access !== 'edit') {
          setError('This is a view link: it cannot calibrate the session.');
          return;
        }
        // the takes' names first: the page never shows a source or sweep it then changes
        const ids = s.document.takes.map((t) => t.recording_id);
        const names = await takeNames(ids);
        setRecordings(ids.map((id) => ({ id, name: names[id] ?? id })));
        setSource(takeWithRole(s.document, 'mounting_calibration') ?? ids[0] ?? 'live');
        setHoldsWorkspace(await holdsSessionWorkspace(s));
        setSession(s);
      },
      (e: unknown) => setError(e instanceof Error ? e.message : String(e)),
    );
  }, [token]);

  // the session's board: its serials (else the session's own), its sweeps
  const [boards, setBoards] = useState<BoardPublic[]>([]);
  const board = boards.find((b) => b.id === doc?.board) ?? null;
  const [workspaceRecordings, setWorkspaceRecordings] = useState<RecordingPublic[]>([]);
  useEffect(() => {
    // the session's workspace's (through the edit link), where its board's sweeps are
    sessionWorkspaceRecordings(token).then(setWorkspaceRecordings, () =>
      setWorkspaceRecordings([]),
    );
  }, [token]);
  /** Every decoded recording of the board (the session's own range sweeps first), else the
   *  session's takes: range calibration may use any of them, but the sweeps are offered first
   *  and the others under "Other takes". Through an edit link alone, the session's takes only
   *  (the link does not reach the workspace's other recordings): the board's sweeps elsewhere
   *  are counted, and one is uploaded into the session instead. */
  const sessionSweeps = new Set(
    (doc?.takes ?? []).filter((t) => t.role === 'range_sweep').map((t) => t.recording_id),
  );
  const inSession = new Set((doc?.takes ?? []).map((t) => t.recording_id));
  const sweepsElsewhere =
    board && !holdsWorkspace
      ? boardSweeps(workspaceRecordings, board).filter((r) => !inSession.has(r.id)).length
      : 0;
  const candidates: { id: string; name: string }[] =
    board && holdsWorkspace
      ? boardSweeps(workspaceRecordings, board, sessionSweeps).map((r) => ({
          id: r.id,
          name: r.name || r.id,
        }))
      : [];
  for (const r of recordings) if (!candidates.some((x) => x.id === r.id)) candidates.push(r);
  const { sweeps, others } = groupSweeps(candidates, sessionSweeps);
  const [sweep, setSweep] = useState<string>('');
  const sweepId =
    (candidates.some((x) => x.id === sweep) ? sweep : '') ||
    (doc ? takeWithRole(doc, 'range_sweep') : null) ||
    sweeps[0]?.id ||
    others[0]?.id ||
    '';
  const notASweep = others.some((x) => x.id === sweepId);
  // the sensors' serials and their range calibrations
  const serials: Partial<SensorSerials> = board
    ? (board.sensors as Partial<SensorSerials>)
    : (doc?.sensor_serials ?? {});
  const serialKey = JSON.stringify(serials);
  useEffect(() => {
    const s = JSON.parse(serialKey) as SensorSerials;
    void Promise.all(
      POSITIONS.map(
        async (p) => [p, s[p] ? await sensorRange(s[p]).catch(() => null) : null] as const,
      ),
    ).then((pairs) =>
      setRanges(Object.fromEntries(pairs) as Record<string, SensorRangeJson | null>),
    );
  }, [serialKey]);

  const rig = doc?.rig ?? null;
  const chains = rig ? chainsOf(rig.bones) : [];

  const onFrame = useCallback(
    (_t: number, v: Float64Array) => {
      const m = wiggle.current.push(v);
      setMoving((prev) => (prev === m ? prev : m));
      coverageRef.current.forEach((c, k) =>
        c.add(v[3 * k] as number, v[3 * k + 1] as number, v[3 * k + 2] as number),
      );
      if (wizards.current.size === 0) return;
      const now: Record<number, ChainStep> = {};
      const tried: Record<string, MountingCalibration> = {};
      const done: Record<string, MountingCalibration> = {};
      for (const [i, w] of wizards.current) {
        const changed = w.push(v);
        now[i] = { stage: w.stage, message: w.message, progress: w.progress, still: w.stillState };
        if (!changed) continue;
        Object.assign(tried, w.results);
        if (w.stage === 'done') {
          Object.assign(done, w.results);
          wizards.current.delete(i);
        }
      }
      setSteps((x) => ({ ...x, ...now }));
      if (Object.keys(tried).length) setResults((r) => ({ ...r, ...tried }));
      const d = docRef.current;
      if (Object.keys(done).length && d) change(withMountings(d, done));
    },
    [change, docRef],
  );

  const onFrameRef = useRef(onFrame);
  onFrameRef.current = onFrame;

  const startFeed = async () => {
    setErrorAt(null);
    try {
      let f: FrameFeed;
      if (source === 'live') {
        const ranged = POSITIONS.map((p) => ranges[p] ?? null);
        f = await liveFeed(
          `calibration ${new Date().toISOString()}`,
          ranged,
          (t, v) => onFrameRef.current(t, v),
          docRef.current?.board ?? null,
          // into the session's workspace through its edit link, as the session page's live take
          sessionUploadsEndpoint(token),
        );
      } else {
        await waitDecoded(source, () => undefined);
        await flush(); // a live take just made: in the saved session, its frames are read by link
        f = await recordingFeed(
          source,
          (t, v) => onFrameRef.current(t, v),
          1,
          () => setFeed(null),
        );
      }
      wiggle.current = new WiggleDetector(f.frameHz); // the frames' measured rate
      setFeed(f);
    } catch (e) {
      setErrorAt({ where: 'source', text: errorText(e) });
    }
  };

  const stopFeed = async () => {
    const f = feed;
    setFeed(null);
    const id = await f?.stop();
    // a live take was uploaded as a recording: it joins the session and can be a sweep
    const d = docRef.current;
    if (id && d && source === 'live') {
      setRecordings((r) => [...r, { id, name: `live take ${new Date().toLocaleTimeString()}` }]);
      change(withTake(d, id, 'range_sweep'));
      setSource(id);
      setSweep(id);
    }
  };
  const [computing, setComputing] = useState<string | null>(null);
  const [rangesLearnt, setRangesLearnt] = useState(0);
  const computeRange = async (p: Position) => {
    const serial = serials[p] ?? '';
    setComputing(p);
    setErrorAt(null);
    try {
      await waitDecoded(sweepId, () => undefined);
      await flush(); // a live sweep just made: the edit link computes from the saved session's
      const made = await computeSensorRange(serial, sweepId, p);
      setRanges((x) => ({ ...x, [p]: made }));
      setRangesLearnt((k) => k + 1); // the board's summary counts it
      return true;
    } catch (e) {
      setErrorAt({ where: `range:${p}`, text: errorText(e) });
      return false;
    } finally {
      setComputing(null);
    }
  };
  /** Every sensor with a serial, one after the other; stops at the first that fails. */
  const computeAllRanges = async () => {
    for (const p of POSITIONS) {
      if (serials[p] && !(await computeRange(p))) return;
    }
  };
  const missingSerials = POSITIONS.filter((p) => !serials[p]);

  useEffect(() => {
    if (!feed) return;
    const id = setInterval(() => setCoverage(coverageRef.current.map((c) => c.fraction)), 250);
    return () => clearInterval(id);
  }, [feed]);

  /** Starts the wizard of chain i, or of every chain (i = 'all': a take posing them at once). */
  const startChain = (which: number | 'all') => {
    const d = docRef.current;
    if (!d?.rig) return;
    const all = chainsOf(d.rig.bones);
    const indices = which === 'all' ? all.map((_, k) => k) : [which];
    const made = new Map<number, MountingWizard>();
    for (const i of indices) {
      const chain = all[i] ?? [];
      const sensors = chain.map((b) =>
        POSITIONS.indexOf(d.sensor_assignment[b.name]?.position as Position),
      );
      if (sensors.some((s) => s < 0)) {
        const missing = chain.filter((_, k) => (sensors[k] as number) < 0);
        setErrorAt({
          where: which === 'all' ? 'chain:all' : `chain:${i}`,
          text: `Assign a sensor to ${missing.map((b) => b.name.replaceAll('_', ' ')).join(', ')} first (under 2. Skeleton).`,
        });
        return;
      }
      made.set(
        i,
        new MountingWizard(
          chain.map((b) => ({ name: b.name, expectA: b.expect_a, expectB: b.expect_b })),
          sensors,
          feed?.frameHz ?? NOMINAL_CYCLE_HZ,
        ),
      );
    }
    setErrorAt(null);
    wizards.current = made;
    setSteps(
      Object.fromEntries(
        indices.map((i) => [i, { stage: 'v', message: '', progress: 0, still: 'filling' }]),
      ) as Record<number, ChainStep>,
    );
    // a recording plays from its start for every chain, as the actor would pose again
    if (source !== 'live' || !feed) {
      void (async () => {
        await stopFeed();
        await startFeed();
      })();
    }
  };

  if (error && !doc) {
    return (
      <section className="session">
        <p className="session__error" role="alert">
          {error}
        </p>
      </section>
    );
  }
  if (!doc || !rig) return <p role="status">Opening the session…</p>;

  return (
    <section className="session" data-testid="calibrate">
      <div className="session__bar">
        <h2 className="session__title">Calibrate: {doc.name || 'session'}</h2>
        <SaveStatus state={save.state} message={save.message} />
        <Link to={`/s/${token}`} onClick={toSession}>
          Back to the session
        </Link>
      </div>
      {error && (
        <p className="session__error" role="alert">
          {error}
        </p>
      )}

      <div className="panel">
        <h3>1. Frames from</h3>
        <div className="transport">
          <select
            className="kit-input kit-select"
            value={source}
            onChange={(e) => {
              setSource(e.target.value);
              // a sweep played is what the ranges are computed from (not a mounting take)
              const role = doc.takes.find((t) => t.recording_id === e.target.value)?.role;
              if (role === 'range_sweep') setSweep(e.target.value);
            }}
            disabled={Boolean(feed)}
            aria-label="frame source"
          >
            {recordings.map((r) => (
              <option key={r.id} value={r.id}>
                recording: {r.name}
              </option>
            ))}
            <option value="live">live: the line-in</option>
          </select>
          {feed ? (
            <Button onClick={() => void stopFeed()}>Stop</Button>
          ) : (
            <Button onClick={() => void startFeed()}>Start</Button>
          )}
          <span role="status">
            {feed
              ? Number.isNaN(feed.progress)
                ? 'listening'
                : `playing the recording`
              : 'stopped'}
            {moving >= 0 ? ` · moving now: ${POSITIONS[moving]}` : ''}
          </span>
        </div>
        {errorFor('source')}
      </div>

      <SkeletonPanel
        doc={{ ...doc, rig }}
        moving={moving}
        listening={Boolean(feed)}
        onChange={change}
      />

      <div className="panel">
        <h3>3. Range calibration, once per sensor</h3>
        <p>
          Turn each sensor slowly through all orientations; the sphere fills in. Then compute its
          range from a recorded sweep (the server fits it and keeps it under the sensor's serial, so
          the board keeps it for every session).
        </p>
        <BoardChooser
          value={doc.board ?? null}
          onChange={(id) => change({ ...doc, board: id })}
          onBoards={setBoards}
          editToken={token}
          refresh={rangesLearnt}
          hint={
            holdsWorkspace
              ? "The sensors' serials come from the board; its sweeps, from any session, are offered below."
              : "The sensors' serials come from the board."
          }
        />
        <div className="transport">
          <label className="kit-field">
            <span className="kit-field__label">Sweep</span>
            <select
              className="kit-input kit-select"
              aria-label="Sweep"
              value={sweepId}
              onChange={(e) => setSweep(e.target.value)}
            >
              {candidates.length === 0 && <option value="">no sweep in this session yet</option>}
              {sweeps.length > 0 && (
                <optgroup label="Sweeps">
                  {sweeps.map((r) => (
                    <option key={r.id} value={r.id}>
                      {r.name}
                    </option>
                  ))}
                </optgroup>
              )}
              {others.length > 0 && (
                <optgroup label="Other takes">
                  {others.map((r) => (
                    <option key={r.id} value={r.id}>
                      {r.name}
                    </option>
                  ))}
                </optgroup>
              )}
            </select>
          </label>
          <Button
            variant="primary"
            disabled={!sweepId || missingSerials.length === POSITIONS.length || computing !== null}
            onClick={() => void computeAllRanges()}
          >
            {computing ? `Computing ${computing}…` : 'Compute every sensor from this sweep'}
          </Button>
          <span className="muted small" data-testid="range-hint">
            {!sweepId
              ? 'Add a sweep to the session: a take recorded while every sensor turned through all orientations.'
              : missingSerials.length
                ? `${missingSerials.join(', ')} ${missingSerials.length === 1 ? 'has' : 'have'} no serial: choose the board above (or type the serial).`
                : `${POSITIONS.filter((p) => ranges[p]).length} of 5 sensors range-calibrated.`}
          </span>
          {notASweep && (
            <span className="muted small" data-testid="not-a-sweep">
              This take is not a range sweep (by its role or name): ranges come out right only from
              a take in which every sensor turned through all orientations.
            </span>
          )}
        </div>
        {!holdsWorkspace && (
          <SweepUpload
            token={token}
            board={doc.board ?? null}
            elsewhere={sweepsElsewhere}
            onUploaded={(id, name) => {
              setRecordings((r) => (r.some((x) => x.id === id) ? r : [...r, { id, name }]));
              const d = docRef.current;
              if (d) change(withTake(d, id, 'range_sweep'));
              setSweep(id);
            }}
          />
        )}
        {POSITIONS.map((p, k) => {
          const r = ranges[p] as
            (SensorRangeJson & { residual_mean_g?: number; coverage?: number }) | null | undefined;
          return (
            <div className="joint" key={p}>
              <span className="joint__name">{p}</span>
              <input
                className="kit-input"
                aria-label={`serial of ${p}`}
                placeholder="serial"
                value={serials[p] ?? ''}
                readOnly={Boolean(board)}
                title={
                  board ? `the serial on board ${board.name} (Edit board to change it)` : undefined
                }
                onChange={(e) => change(withSerial(doc, p, e.target.value))}
              />
              <span className={r ? 'quality--good' : 'quality--bad'}>
                {r
                  ? `range calibrated${r.residual_mean_g !== undefined ? `, ±${significant(r.residual_mean_g)} g` : ''}`
                  : 'no range calibration'}
              </span>
              <CoverageDots fraction={coverage[k] ?? 0} hits={coverageRef.current[k]?.hit} />
              <Button
                disabled={!serials[p] || !sweepId || computing !== null}
                onClick={() => void computeRange(p)}
              >
                {computing === p ? 'Computing…' : 'Compute from the selected sweep'}
              </Button>
              {errorFor(`range:${p}`)}
            </div>
          );
        })}
      </div>

      <div className="panel">
        <h3>4. Mounting calibration, chain by chain</h3>
        {source !== 'live' && chains.length > 1 && (
          <div className="transport">
            <Button variant="primary" onClick={() => startChain('all')}>
              Calibrate every chain from this take
            </Button>
            <span className="muted small">
              when the take holds every chain's poses at once (the simulator's does); else one chain
              at a time below
            </span>
            {errorFor('chain:all')}
          </div>
        )}
        {chains.map((chain, i) => {
          const pr = posePrompts((chain[0] as RigBone).name);
          const step = steps[i];
          const active = step !== undefined && wizards.current.has(i);
          return (
            <div className="joint" key={chain.map((b) => b.name).join()} data-chain={i}>
              <span className="joint__name">
                {chain.map((b) => b.name.replaceAll('_', ' ')).join(' + ')}
              </span>
              <Button onClick={() => startChain(i)}>{active ? 'Start again' : 'Calibrate'}</Button>
              {active && (
                <span role="status" data-testid="pose-prompt">
                  {step.stage === 'v' ? `Pose 1: ${pr.v}` : `Pose 2: ${pr.h}`} —{' '}
                  {step.still === 'moved'
                    ? 'you moved, so the count starts again: hold still'
                    : step.still === 'same_as_before'
                      ? 'still, but in pose 1: change to pose 2 and hold it'
                      : `hold still (${Math.round(step.progress * 100)} %)`}
                </span>
              )}
              {errorFor(`chain:${i}`)}
              {step?.message && <span>{step.message}</span>}
              {chain.map((b) => {
                const c = results[b.name] ?? doc.mounting_calibrations[b.name];
                if (!c) return null;
                return (
                  <span
                    key={b.name}
                    className={c.problems.length === 0 ? 'quality--good' : 'quality--bad'}
                  >
                    {mountingQualityText(b.name, c)}
                  </span>
                );
              })}
            </div>
          );
        })}
      </div>

      <NextStep
        token={token}
        doc={{ ...doc, rig }}
        names={recordings}
        ranged={ranges}
        onOpen={toSession}
      />
    </section>
  );
}

/** Where the wizard leads: the session page, playing the take, with what is still missing. */
function NextStep({
  token,
  doc,
  names,
  ranged,
  onOpen,
}: {
  token: string;
  onOpen: (e: { preventDefault(): void }) => void;
  doc: SessionDoc & { rig: NonNullable<SessionDoc['rig']> };
  names: readonly { id: string; name: string }[];
  ranged: Record<string, SensorRangeJson | null>;
}) {
  const withSensor = doc.rig.bones.filter((b) => doc.sensor_assignment[b.name]);
  const calibrated = withSensor.filter((b) => doc.mounting_calibrations[b.name]);
  const unranged = withSensor
    .map((b) => doc.sensor_assignment[b.name]?.position as Position)
    .filter((p) => !ranged[p]);
  const take = playedTake(doc);
  const takeName = names.find((r) => r.id === take)?.name;
  const missing = [
    withSensor.length === 0 ? 'assign the sensors to bones (2.)' : null,
    unranged.length ? `range-calibrate ${unranged.join(', ')} (3.)` : null,
    withSensor.length > 0 && calibrated.length < withSensor.length
      ? `calibrate the mounting of ${withSensor
          .filter((b) => !doc.mounting_calibrations[b.name])
          .map((b) => b.name.replaceAll('_', ' '))
          .join(', ')} (4.)`
      : null,
  ].filter(Boolean);
  return (
    <div className="panel" data-testid="next-step">
      <h3>5. Play it</h3>
      <p data-testid="next-step-state">
        {missing.length
          ? `Still to do: ${missing.join('; ')}.`
          : `Every bone with a sensor is calibrated (${calibrated.length} of ${doc.rig.bones.length}).`}
      </p>
      <Link
        className={`kit-button ${missing.length ? 'kit-button--secondary' : 'kit-button--primary'}`}
        to={`/s/${token}`}
        onClick={onOpen}
      >
        {takeName ? `Play “${takeName}” on the session page` : 'Open the session page'}
      </Link>
    </div>
  );
}
