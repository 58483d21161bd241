/**
 * Sessions: the visitor's sessions (most recent first: open, rename, delete), a new one from
 * recordings on this server (the take to animate, and the mounting-calibration take if there
 * is one), or the demo. A session is reached by its link (/s/{token}); this browser keeps the
 * edit links of the sessions it made or opened.
 */
import { useEffect, useState } from 'react';
import { Link, useNavigate } from 'react-router-dom';
import {
  createSession,
  demoInfo,
  listRecordings,
  type DemoInfo,
  type RecordingPublic,
} from '../api/client';
import { currentBoardId } from '../session/boards';
import { TEMPLATES } from '../session/document';
import { sessionFromTakes, type NewTake } from '../session/newSession';
import { SessionList } from './SessionList';
import { Button, Input, Select } from './kit/kit';
import './session.css';

export function SessionsPage() {
  const [recordings, setRecordings] = useState<RecordingPublic[]>([]);
  const [demo, setDemo] = useState<DemoInfo | null>(null);
  const [name, setName] = useState('');
  const [take, setTake] = useState('');
  const [calibration, setCalibration] = useState('');
  const [sweep, setSweep] = useState('');
  const [template, setTemplate] = useState('upper_body');
  const [error, setError] = useState<string | null>(null);
  const navigate = useNavigate();

  useEffect(() => {
    listRecordings().then(setRecordings, () => setRecordings([]));
    demoInfo().then(setDemo, () => setDemo(null));
  }, []);

  const create = async () => {
    setError(null);
    try {
      const takes: NewTake[] = [];
      if (sweep) takes.push({ recordingId: sweep, role: 'range_sweep' });
      if (calibration) takes.push({ recordingId: calibration, role: 'mounting_calibration' });
      if (take) takes.push({ recordingId: take, role: 'motion' });
      const doc = sessionFromTakes(name, template, takes, {}, currentBoardId());
      const made = await createSession(doc);
      navigate(`/s/${made.edit_token}/calibrate`);
    } catch (e) {
      setError(e instanceof Error ? e.message : String(e));
    }
  };

  return (
    <section className="session">
      <div className="panel">
        <h2>Your sessions</h2>
        <SessionList />
      </div>
      {demo?.available && (
        <div className="demo-offer">
          <strong>
            {demo.first_start ? 'New here? ' : ''}See the whole method work without the board:
          </strong>
          <Link to="/demo">open the demo session</Link>
        </div>
      )}
      <div className="panel demo-offer">
        <h2>New session</h2>
        <Input
          label="Name"
          aria-label="session name"
          value={name}
          onChange={(e) => setName(e.target.value)}
        />
        <Select
          label="Skeleton"
          value={template}
          onChange={(e) => setTemplate(e.target.value)}
          options={Object.entries(TEMPLATES).map(([k, t]) => ({ value: k, label: t.label }))}
        />
        {(
          [
            ['Take to animate', take, setTake],
            ['Mounting-calibration take', calibration, setCalibration],
            ['Range-sweep take', sweep, setSweep],
          ] as const
        ).map(([label, value, set]) => (
          <Select
            key={label}
            label={label}
            value={value}
            onChange={(e) => set(e.target.value)}
            options={[
              { value: '', label: 'none' },
              ...recordings.map((r) => ({
                value: r.id,
                label: `${r.name || r.id} (${r.duration_s.toFixed(0)} s, ${r.status})`,
              })),
            ]}
          />
        ))}
        <Button onClick={() => void create()}>Create and calibrate</Button>
        {error && (
          <p className="session__error" role="alert">
            {error}
          </p>
        )}
      </div>
    </section>
  );
}
