/**
 * The step after /upload (issue 12, item 7): the uploaded takes, each in the role chosen beside
 * it, become a session with the chosen skeleton and the upload's board, and the wizard opens on
 * it. Without this the newcomer had to find /sessions, whose form knew no range sweep.
 */
import { useState } from 'react';
import { useNavigate } from 'react-router-dom';
import { createSession } from '../api/client';
import type { BoardPublic } from '../api/client';
import type { BoardSerials } from '../session/boardSerials';
import { TEMPLATES } from '../session/document';
import { sessionFromTakes, type NewTake } from '../session/newSession';
import { Button, Input, Select, StatusLine } from './kit/kit';

export function NewSessionFromUploads({
  takes,
  board,
}: {
  takes: readonly NewTake[];
  /** The board the takes were uploaded with (the session records with it too). */
  board: BoardPublic | null;
}) {
  const [name, setName] = useState('');
  const [template, setTemplate] = useState('upper_body');
  const [busy, setBusy] = useState(false);
  const [error, setError] = useState<string | null>(null);
  const navigate = useNavigate();
  const counts = (['range_sweep', 'mounting_calibration', 'motion'] as const).map(
    (r) => takes.filter((t) => t.role === r).length,
  );

  const make = async () => {
    setBusy(true);
    setError(null);
    try {
      const serials = (board?.sensors ?? {}) as BoardSerials;
      const doc = sessionFromTakes(name, template, takes, serials, board?.id ?? null);
      const made = await createSession(doc);
      navigate(`/s/${made.edit_token}/calibrate`);
    } catch (e) {
      setError(`The session was not made: ${e instanceof Error ? e.message : String(e)}`);
      setBusy(false);
    }
  };

  return (
    <div className="upload__next" data-testid="new-session">
      <h2>Next: a session with these takes</h2>
      <p className="muted small">
        {counts[0]} range sweep(s), {counts[1]} mounting calibration(s), {counts[2]} motion take(s);
        change a take's role beside it. The wizard opens on the new session.
      </p>
      <div className="upload__next-fields">
        <Input
          label="Session name"
          value={name}
          placeholder="e.g. Walk, 16 December"
          onChange={(e) => setName(e.target.value)}
        />
        <Select
          label="Skeleton"
          value={template}
          onChange={(e) => setTemplate(e.target.value)}
          options={Object.entries(TEMPLATES).map(([value, t]) => ({ value, label: t.label }))}
        />
        <Button variant="primary" disabled={busy || takes.length === 0} onClick={() => void make()}>
          {busy ? 'Making the session…' : 'Make the session and calibrate'}
        </Button>
      </div>
      {error && <StatusLine tone="problem">{error}</StatusLine>}
    </div>
  );
}
