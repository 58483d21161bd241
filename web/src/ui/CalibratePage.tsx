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
import { Link, useParams } from 'react-router-dom';
import { calibrateChain } from '../mocap/chainCalibration';
import { Coverage } from '../mocap/coverage';
import { POSE_V_GRAVITY_LIMB, type MountingCalibration } from '../mocap/mounting';
import type { SensorRangeJson } from '../mocap/rangeCal';
import { StillDetector, type StillPose } from '../mocap/stillness';
import { WiggleDetector } from '../mocap/wiggle';
import { loadSession, rangeCalibration, recordingStatus, waitDecoded } from '../session/api';
import { Autosaver, type SaveState } from '../session/Autosaver';
import {
  POSITIONS,
  TEMPLATES,
  mountingQualityText,
  takeWithRole,
  templateRig,
  withMountings,
  withSerial,
  withTake,
  type Position,
  type Rig,
  type RigBone,
  type SensorSerials,
  type SessionDoc,
} from '../session/document';
import { liveFeed, recordingFeed, type FrameFeed } from '../session/frameFeed';
import './session.css';

/** A bone whose pose V is not "bone down" (a torso, a pelvis: up). */
function heldUpright(b: RigBone): boolean {
  return b.expect_b.some((x, i) => x !== POSE_V_GRAVITY_LIMB[i]);
}

/** Chains: runs of bones where each has exactly one child (an arm, a leg), roots alone. */
export function chainsOf(rig: Rig): RigBone[][] {
  const children = (name: string) => rig.bones.filter((b) => b.parent === name);
  const chains: RigBone[][] = [];
  const byName = (name: string | null) => rig.bones.find((b) => b.name === name);
  // a chain starts at a root, after a fork, or after a root held differently (torso, pelvis)
  const starts = rig.bones.filter((b) => {
    if (b.parent === null) return true;
    const parent = byName(b.parent);
    return children(b.parent).length !== 1 || (parent?.parent === null && heldUpright(parent));
  });
  for (const s of starts) {
    const chain = [s];
    let cur = s;
    for (;;) {
      const kids = children(cur.name);
      if (kids.length !== 1 || starts.includes(kids[0] as RigBone)) break;
      cur = kids[0] as RigBone;
      chain.push(cur);
    }
    chains.push(chain);
  }
  return chains;
}

/** What to ask the actor for, per chain (pose V first: it is the rest pose). */
function prompts(first: RigBone): { v: string; h: string } {
  const n = first.name;
  if (/torso|pelvis|spine/.test(n))
    return { v: 'Stand upright and still', h: 'Lie on your back, face up' };
  if (/thigh|leg|shin/.test(n))
    return { v: 'Stand straight, legs hanging', h: 'Lie on your back, leg straight' };
  return { v: 'Let the arm hang straight down', h: 'Raise it forward to horizontal, palm down' };
}

type ChainStep = { stage: 'v' | 'h' | 'done'; vPose: StillPose | null; message: string };

export function CalibratePage() {
  const { token = '' } = useParams();
  const [doc, setDoc] = useState<SessionDoc | null>(null);
  const [error, setError] = useState<string | null>(null);
  const [save, setSave] = useState<SaveState>('saved');
  const [source, setSource] = useState<string>('');
  const [recordings, setRecordings] = useState<{ id: string; name: string }[]>([]);
  const [feed, setFeed] = useState<FrameFeed | null>(null);
  const [moving, setMoving] = useState(-1);
  const [chainIndex, setChainIndex] = useState<number | null>(null);
  const [step, setStep] = useState<ChainStep>({ stage: 'v', vPose: null, message: '' });
  const [stillProgress, setStillProgress] = useState(0);
  const [results, setResults] = useState<Record<string, MountingCalibration>>({});
  const [ranges, setRanges] = useState<Record<string, SensorRangeJson | null>>({});
  const [coverage, setCoverage] = useState<number[]>([0, 0, 0, 0, 0]);
  const saver = useRef<Autosaver | null>(null);
  const docRef = useRef<SessionDoc | null>(null);
  const wiggle = useRef(new WiggleDetector(60));
  const still = useRef<StillDetector | null>(null);
  const stepRef = useRef(step);
  const coverageRef = useRef(POSITIONS.map(() => new Coverage()));
  stepRef.current = step;

  useEffect(() => {
    loadSession(token).then(
      async (s) => {
        if (s.access !== 'edit') {
          setError('This is a view link: it cannot calibrate the session.');
          return;
        }
        // a session made without a skeleton starts with the upper body
        const d: SessionDoc = s.document.rig
          ? s.document
          : { ...s.document, rig: templateRig('upper_body') };
        docRef.current = d;
        setDoc(d);
        saver.current = new Autosaver(token, s.etag, (st) => setSave(st));
        const named = await Promise.all(
          s.document.takes.map(({ recording_id: id }) =>
            recordingStatus(id).then(
              (r) => ({ id, name: r.name || id }),
              () => ({ id, name: id }),
            ),
          ),
        );
        setRecordings(named);
        setSource(takeWithRole(s.document, 'mounting_calibration') ?? named[0]?.id ?? 'live');
      },
      (e: unknown) => setError(e instanceof Error ? e.message : String(e)),
    );
    return () => {
      void saver.current?.flush();
      saver.current?.dispose();
    };
  }, [token]);

  const change = useCallback((next: SessionDoc) => {
    docRef.current = next;
    setDoc(next);
    saver.current?.change(next);
  }, []);

  // the sensors' serials and their range calibrations
  const serials: Partial<SensorSerials> = doc?.sensor_serials ?? {};
  const serialKey = JSON.stringify(serials);
  useEffect(() => {
    const s = JSON.parse(serialKey) as SensorSerials;
    void Promise.all(
      POSITIONS.map(
        async (p) => [p, s[p] ? await rangeCalibration(s[p]).catch(() => null) : null] as const,
      ),
    ).then((pairs) =>
      setRanges(Object.fromEntries(pairs) as Record<string, SensorRangeJson | null>),
    );
  }, [serialKey]);

  const rig = doc?.rig ?? null;
  const chains = rig ? chainsOf(rig) : [];

  const onFrame = useCallback(
    (_t: number, v: Float64Array) => {
      const m = wiggle.current.push(v);
      setMoving((prev) => (prev === m ? prev : m));
      coverageRef.current.forEach((c, k) =>
        c.add(v[3 * k] as number, v[3 * k + 1] as number, v[3 * k + 2] as number),
      );
      const detector = still.current;
      const d = docRef.current;
      if (!detector || chainIndex === null || !d?.rig) return;
      const pose = detector.push(v);
      setStillProgress(detector.progress);
      if (!pose) return;
      const chain = chainsOf(d.rig)[chainIndex] ?? [];
      const st = stepRef.current;
      if (st.stage === 'v') {
        detector.setPrevious(pose.means);
        setStep({ stage: 'h', vPose: pose, message: 'Pose 1 taken.' });
        return;
      }
      if (st.stage !== 'h' || !st.vPose) return;
      // every bone of the chain at once (several sensors per pose)
      const { calibrations: out, problems } = calibrateChain(
        chain.map((b) => ({ name: b.name, expectA: b.expect_a, expectB: b.expect_b })),
        pose.samples,
        (st.vPose as StillPose).samples,
      );
      setResults((r) => ({ ...r, ...out }));
      if (problems.length) {
        detector.setPrevious(null);
        setStep({ stage: 'v', vPose: null, message: `Once more, please: ${problems.join('; ')}` });
        return;
      }
      change(withMountings(d, out));
      still.current = null;
      setStep({ stage: 'done', vPose: null, message: 'Calibrated and saved.' });
    },
    [chainIndex, change],
  );

  const onFrameRef = useRef(onFrame);
  onFrameRef.current = onFrame;

  const startFeed = async () => {
    setError(null);
    wiggle.current = new WiggleDetector(60);
    try {
      let f: FrameFeed;
      if (source === 'live') {
        const ranged = POSITIONS.map((p) => ranges[p] ?? null);
        f = await liveFeed(`calibration ${new Date().toISOString()}`, ranged, (t, v) =>
          onFrameRef.current(t, v),
        );
      } else {
        await waitDecoded(source, () => undefined);
        f = await recordingFeed(
          source,
          (t, v) => onFrameRef.current(t, v),
          1,
          () => setFeed(null),
        );
      }
      setFeed(f);
    } catch (e) {
      setError(e instanceof Error ? e.message : String(e));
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
    }
  };
  const [computing, setComputing] = useState<string | null>(null);
  const computeRange = async (p: Position) => {
    const serial = serials[p] ?? '';
    setComputing(p);
    setError(null);
    try {
      await waitDecoded(source, () => undefined);
      const res = await fetch(`/api/sensors/${encodeURIComponent(serial)}/range-calibration`, {
        method: 'POST',
        headers: { 'Content-Type': 'application/json' },
        body: JSON.stringify({ recording_id: source, position: p }),
      });
      const body = (await res.json()) as { detail?: string; calibration?: SensorRangeJson };
      if (!res.ok) setError(body.detail ?? `range calibration failed (${res.status})`);
      else setRanges((x) => ({ ...x, [p]: body.calibration ?? null }));
    } catch (e) {
      setError(e instanceof Error ? e.message : String(e));
    } finally {
      setComputing(null);
    }
  };

  useEffect(() => {
    if (!feed) return;
    const id = setInterval(() => setCoverage(coverageRef.current.map((c) => c.fraction)), 250);
    return () => clearInterval(id);
  }, [feed]);

  const startChain = (i: number) => {
    const d = docRef.current;
    if (!d?.rig) return;
    const chain = chainsOf(d.rig)[i] ?? [];
    const sensors = chain.map((b) =>
      POSITIONS.indexOf(d.sensor_assignment[b.name]?.position as Position),
    );
    if (sensors.some((s) => s < 0)) {
      setError('Assign a sensor to every bone of this chain first.');
      return;
    }
    still.current = new StillDetector(sensors, Math.max(10, Math.round(feed?.frameHz ?? 60)));
    setChainIndex(i);
    setStep({ stage: 'v', vPose: null, message: '' });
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

  const setRig = (next: Rig) => change({ ...doc, rig: next });
  const setBone = (i: number, patch: Partial<RigBone>) =>
    setRig({ ...rig, bones: rig.bones.map((b, k) => (k === i ? { ...b, ...patch } : b)) });

  return (
    <section className="session" data-testid="calibrate">
      <div className="session__bar">
        <h2 className="session__title">Calibrate: {doc.name || 'session'}</h2>
        <span className="session__save" data-save-state={save}>
          {save === 'saved'
            ? 'All changes saved'
            : save === 'conflict'
              ? 'Not saved: another editor saved first; reload'
              : 'Saving…'}
        </span>
        <Link to={`/s/${token}`}>Back to the session</Link>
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
            value={source}
            onChange={(e) => setSource(e.target.value)}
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
            <button type="button" onClick={() => void stopFeed()}>
              Stop
            </button>
          ) : (
            <button type="button" onClick={() => void startFeed()}>
              Start
            </button>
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
      </div>

      <div className="panel">
        <h3>2. Skeleton</h3>
        <label>
          Template{' '}
          <select
            value={rig.template in TEMPLATES ? rig.template : ''}
            onChange={(e) => {
              const t = TEMPLATES[e.target.value];
              if (t) setRig(structuredClone(t.rig));
            }}
          >
            {!(rig.template in TEMPLATES) && <option value="">{rig.template}</option>}
            {Object.entries(TEMPLATES).map(([k, t]) => (
              <option key={k} value={k}>
                {t.label}
              </option>
            ))}
          </select>
        </label>
        <label>
          Root (m){' '}
          {[0, 1, 2].map((a) => (
            <input
              key={a}
              type="number"
              step={0.05}
              aria-label={`root ${'xyz'[a]}`}
              value={rig.root_m[a]}
              onChange={(e) => {
                const r = [...rig.root_m] as [number, number, number];
                r[a] = Number(e.target.value);
                setRig({ ...rig, root_m: r });
              }}
            />
          ))}
        </label>
        {rig.bones.map((b, i) => {
          const pos = doc.sensor_assignment[b.name]?.position;
          const isMoving = moving >= 0 && POSITIONS[moving] === pos;
          return (
            <div
              className="joint"
              key={b.name}
              data-bone={b.name}
              style={isMoving ? { outline: '2px solid #ffd60a' } : undefined}
            >
              <span className="joint__name">{b.name.replaceAll('_', ' ')}</span>
              <label>
                <input
                  type="number"
                  step={1}
                  aria-label={`length of ${b.name} in cm`}
                  value={Math.round(b.length_m * 100)}
                  onChange={(e) => setBone(i, { length_m: Number(e.target.value) / 100 })}
                />{' '}
                cm
              </label>
              <select
                aria-label={`sensor of ${b.name}`}
                value={pos ?? ''}
                onChange={(e) => {
                  const assignment = { ...doc.sensor_assignment };
                  if (e.target.value) assignment[b.name] = { position: e.target.value as Position };
                  else delete assignment[b.name];
                  change({ ...doc, sensor_assignment: assignment });
                }}
              >
                <option value="">no sensor</option>
                {POSITIONS.map((p) => (
                  <option key={p} value={p}>
                    {p}
                  </option>
                ))}
              </select>
              <button
                type="button"
                disabled={moving < 0}
                onClick={() =>
                  change({
                    ...doc,
                    sensor_assignment: {
                      ...doc.sensor_assignment,
                      [b.name]: { position: POSITIONS[moving] as Position },
                    },
                  })
                }
              >
                {moving >= 0 ? `Use the moving one (${POSITIONS[moving]})` : 'Wiggle this limb…'}
              </button>
            </div>
          );
        })}
      </div>

      <div className="panel">
        <h3>3. Range calibration, once per sensor</h3>
        <p>
          Turn each sensor slowly through all orientations; the sphere fills in. Then compute its
          range from the recorded sweep (the server fits it and keeps it under the sensor's serial).
        </p>
        {POSITIONS.map((p, k) => {
          const r = ranges[p] as
            (SensorRangeJson & { residual_mean_g?: number; coverage?: number }) | null | undefined;
          return (
            <div className="joint" key={p}>
              <span className="joint__name">{p}</span>
              <input
                aria-label={`serial of ${p}`}
                placeholder="serial"
                value={serials[p] ?? ''}
                onChange={(e) => change(withSerial(doc, p, e.target.value))}
              />
              <span className={r ? 'quality--good' : 'quality--bad'}>
                {r
                  ? `range calibrated${r.residual_mean_g !== undefined ? `, ±${r.residual_mean_g.toFixed(3)} g` : ''}`
                  : 'no range calibration'}
              </span>
              <CoverageDots fraction={coverage[k] ?? 0} hits={coverageRef.current[k]?.hit} />
              <button
                type="button"
                disabled={!serials[p] || source === 'live' || Boolean(feed) || computing !== null}
                onClick={() => void computeRange(p)}
              >
                {computing === p ? 'Computing…' : 'Compute from the selected sweep'}
              </button>
            </div>
          );
        })}
      </div>

      <div className="panel">
        <h3>4. Mounting calibration, chain by chain</h3>
        {chains.map((chain, i) => {
          const pr = prompts(chain[0] as RigBone);
          const active = chainIndex === i;
          return (
            <div className="joint" key={chain.map((b) => b.name).join()} data-chain={i}>
              <span className="joint__name">
                {chain.map((b) => b.name.replaceAll('_', ' ')).join(' + ')}
              </span>
              <button type="button" onClick={() => startChain(i)}>
                {active && step.stage !== 'done' ? 'Start again' : 'Calibrate'}
              </button>
              {active && step.stage !== 'done' && (
                <span role="status" data-testid="pose-prompt">
                  {step.stage === 'v' ? `Pose 1: ${pr.v}` : `Pose 2: ${pr.h}`} — hold still (
                  {Math.round(stillProgress * 100)} %)
                </span>
              )}
              {active && step.message && <span>{step.message}</span>}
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
    </section>
  );
}

/** The coverage sphere: the sweep's 32 directions, seen from above (z up) and below. */
function CoverageDots({ fraction, hits }: { fraction: number; hits: Uint8Array | undefined }) {
  const c = new Coverage();
  return (
    <svg width={92} height={44} role="img" aria-label={`coverage ${Math.round(100 * fraction)} %`}>
      {[0, 1].map((side) => (
        <circle key={side} cx={22 + 48 * side} cy={22} r={20} fill="none" stroke="#556070" />
      ))}
      {Array.from({ length: c.count }, (_, i) => {
        const x = c.directions[3 * i] as number;
        const y = c.directions[3 * i + 1] as number;
        const z = c.directions[3 * i + 2] as number;
        const side = z >= 0 ? 0 : 1;
        return (
          <circle
            key={i}
            cx={22 + 48 * side + 18 * x}
            cy={22 - 18 * y}
            r={2.6}
            fill={hits?.[i] ? '#2ec27e' : '#39404c'}
          />
        );
      })}
    </svg>
  );
}
