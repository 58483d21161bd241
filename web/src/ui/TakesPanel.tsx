/**
 * The session's takes (issue 12, item 2): each with its role, reordered, removed, played; more
 * added from the server's recordings (or uploaded on /upload first). Edits go to the document.
 */
import { useEffect, useState } from 'react';
import { Link } from 'react-router-dom';
import { listRecordings, type RecordingPublic } from '../api/client';
import { withTake, type SessionDoc, type TakeRole } from '../session/document';
import { TAKE_ROLES, movedTake, withTakeRole, withoutTake } from '../session/takes';

export function TakesPanel({
  doc,
  names,
  playing,
  onChange,
  onPlay,
}: {
  doc: SessionDoc;
  names: Readonly<Record<string, string>>;
  playing: string | null;
  onChange: (doc: SessionDoc) => void;
  onPlay: (recordingId: string) => void;
}) {
  const [recordings, setRecordings] = useState<RecordingPublic[]>([]);
  const [adding, setAdding] = useState('');
  const [role, setRole] = useState<TakeRole>('motion');
  useEffect(() => {
    listRecordings().then(setRecordings, () => setRecordings([]));
  }, []);
  const inSession = new Set(doc.takes.map((t) => t.recording_id));
  const addable = recordings.filter((r) => !inSession.has(r.id));
  const nameOf = (id: string) =>
    names[id] ?? recordings.find((r) => r.id === id)?.name ?? 'a recording';

  return (
    <div className="panel" data-testid="takes">
      <h3>Takes</h3>
      {doc.takes.length === 0 && <p className="muted">No takes yet: add a recording below.</p>}
      {doc.takes.map((t, i) => (
        <div className="joint" key={t.recording_id} data-take={nameOf(t.recording_id)}>
          <span className="joint__name">
            {nameOf(t.recording_id)}
            {playing === t.recording_id ? ' (playing)' : ''}
          </span>
          <select
            aria-label={`role of ${nameOf(t.recording_id)}`}
            value={t.role}
            onChange={(e) =>
              onChange(withTakeRole(doc, t.recording_id, e.target.value as TakeRole))
            }
          >
            {TAKE_ROLES.map((r) => (
              <option key={r.role} value={r.role}>
                {r.label}
              </option>
            ))}
          </select>
          <button
            type="button"
            aria-label={`move ${nameOf(t.recording_id)} up`}
            disabled={i === 0}
            onClick={() => onChange(movedTake(doc, t.recording_id, -1))}
          >
            ↑
          </button>
          <button
            type="button"
            aria-label={`move ${nameOf(t.recording_id)} down`}
            disabled={i === doc.takes.length - 1}
            onClick={() => onChange(movedTake(doc, t.recording_id, 1))}
          >
            ↓
          </button>
          {playing !== t.recording_id && (
            <button type="button" onClick={() => onPlay(t.recording_id)}>
              Play
            </button>
          )}
          <button type="button" onClick={() => onChange(withoutTake(doc, t.recording_id))}>
            Remove
          </button>
        </div>
      ))}
      <div className="joint">
        <select
          aria-label="recording to add"
          value={adding}
          onChange={(e) => setAdding(e.target.value)}
        >
          <option value="">add a recording…</option>
          {addable.map((r) => (
            <option key={r.id} value={r.id}>
              {r.name || 'Untitled recording'} ({Math.round(r.duration_s)} s)
            </option>
          ))}
        </select>
        <select
          aria-label="role of the added take"
          value={role}
          onChange={(e) => setRole(e.target.value as TakeRole)}
        >
          {TAKE_ROLES.map((r) => (
            <option key={r.role} value={r.role}>
              as {r.label}
            </option>
          ))}
        </select>
        <button
          type="button"
          disabled={!adding}
          onClick={() => {
            onChange(withTake(doc, adding, role));
            setAdding('');
          }}
        >
          Add
        </button>
      </div>
      <p className="muted small">
        New recordings: <Link to="/upload">upload WAVs</Link> or{' '}
        <Link to="/capture">capture one</Link>, then add them here.
      </p>
    </div>
  );
}
