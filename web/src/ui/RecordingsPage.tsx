/**
 * /recordings: every recording, newest first, with its decode status; those still decoding
 * follow their server-sent events, the rest of the list refreshes while anything is pending.
 * Each opens in a new session (as its motion take), is renamed in place or deleted.
 */
import { useCallback, useEffect, useState } from 'react';
import { useNavigate } from 'react-router-dom';
import {
  api,
  apiErrorText,
  createSession,
  deleteRecording,
  recordingUrl,
  renameRecording,
  type RecordingPublic,
} from '../api/client';
import { emptyDocument, withTake } from '../session/document';
import { describeProgress, watchRecording } from '../api/recordingEvents';
import { workspaceLink, workspaceLinkRefused, workspaceToken } from '../api/workspace';
import { formatBytes, formatDuration } from '../capture/fileCheck';
import { formatRate } from '../capture/statusText';
import { Button, Input, StatusLine } from './kit/kit';
import { ProgressBar } from './ProgressBar';
import './pages.css';

const MAX_EVENT_STREAMS = 3; // each holds a connection; browsers allow ~6 per host
const REFRESH_MS = 5000;

export function RecordingsPage() {
  const [items, setItems] = useState<RecordingPublic[] | null>(null);
  const [count, setCount] = useState(0);
  const [error, setError] = useState<string | null>(null);
  const [renaming, setRenaming] = useState<{ id: string; name: string } | null>(null);
  const [confirming, setConfirming] = useState<string | null>(null);
  const [rowError, setRowError] = useState<{ id: string; text: string } | null>(null);
  const [copied, setCopied] = useState<{ ok: boolean; text: string } | null>(null);
  const navigate = useNavigate();

  const load = useCallback(async () => {
    try {
      const {
        data,
        error: apiError,
        response,
      } = await api.GET('/api/w/{workspace_token}/recordings', {
        params: { path: { workspace_token: workspaceToken() }, query: { limit: 200 } },
      });
      if (!data) {
        setError(apiErrorText(apiError, response));
        return;
      }
      setItems(data.items);
      setCount(data.count);
      setError(null);
    } catch (e) {
      setError(apiErrorText(e));
    }
  }, []);

  useEffect(() => {
    void load();
  }, [load]);

  const pending = (items ?? []).filter((r) => r.status === 'queued' || r.status === 'decoding');
  const pendingKey = pending.map((r) => r.id).join(',');

  // Live progress for the first few pending recordings; a refresh when one ends.
  useEffect(() => {
    const ids = pendingKey ? pendingKey.split(',').slice(0, MAX_EVENT_STREAMS) : [];
    const stops = ids.map((id) =>
      watchRecording(id, (event) => {
        setItems((list) =>
          (list ?? []).map((r) =>
            r.id === id
              ? { ...r, status: event.status, progress: event.progress, error: event.error }
              : r,
          ),
        );
        if (event.status === 'done' || event.status === 'failed') void load();
      }),
    );
    const timer = ids.length ? setInterval(() => void load(), REFRESH_MS) : null;
    return () => {
      stops.forEach((stop) => stop());
      if (timer) clearInterval(timer);
    };
  }, [pendingKey, load]);

  const act = async (id: string, what: () => Promise<void>) => {
    setRowError(null);
    try {
      await what();
    } catch (e) {
      setRowError({ id, text: e instanceof Error ? e.message : String(e) });
    }
  };
  const openInSession = (r: RecordingPublic) =>
    act(r.id, async () => {
      const doc = withTake(emptyDocument(r.name || 'New session'), r.id, 'motion');
      const made = await createSession({ ...doc, active_take: r.id });
      navigate(`/s/${made.edit_token}`);
    });
  const rename = (id: string, name: string) =>
    act(id, async () => {
      await renameRecording(id, name);
      setRenaming(null);
      await load();
    });
  const remove = (id: string) =>
    act(id, async () => {
      await deleteRecording(id);
      setConfirming(null);
      await load();
    });

  return (
    <section className="page recordings">
      <div className="page__title-row">
        <h1>Recordings</h1>
        <Button onClick={() => void load()}>Refresh</Button>
      </div>
      <p className="muted" data-testid="workspace-link">
        These are this workspace&apos;s recordings. Whoever opens its link has them all (and can add
        and delete): <code>{workspaceLink()}</code>{' '}
        <Button onClick={() => void copyLink().then(setCopied)}>Copy the workspace link</Button>
      </p>
      {copied && (
        <StatusLine tone={copied.ok ? 'ok' : 'problem'} data-testid="workspace-link-copied">
          {copied.text}
        </StatusLine>
      )}
      {workspaceLinkRefused() ? (
        <StatusLine tone="problem">
          The workspace link you opened is unknown to this server (cut short, mistyped, or its
          workspace was deleted), so this browser stays in its own workspace: ask for the link
          again.
        </StatusLine>
      ) : null}
      {error ? <StatusLine tone="problem">{error}</StatusLine> : null}
      {items === null && !error ? <p className="muted">Loading…</p> : null}
      {items?.length === 0 ? (
        <p className="muted">No recordings yet: capture one live or upload a WAV.</p>
      ) : null}
      {items && items.length > 0 ? (
        <table className="table" data-testid="recordings">
          <thead>
            <tr>
              <th>name</th>
              <th>recorded</th>
              <th>audio</th>
              <th>status</th>
              <th>frames</th>
              <th />
            </tr>
          </thead>
          <tbody>
            {items.map((r) => (
              <tr key={r.id} data-recording-id={r.id} data-status={r.status}>
                <td>
                  {renaming?.id === r.id ? (
                    <form
                      className="recordings__rename"
                      onSubmit={(e) => {
                        e.preventDefault();
                        void rename(r.id, renaming.name);
                      }}
                    >
                      <Input
                        label={`new name of ${r.name || r.id}`}
                        hideLabel
                        value={renaming.name}
                        autoFocus
                        onChange={(e) => setRenaming({ id: r.id, name: e.target.value })}
                      />
                      <Button type="submit" variant="primary">
                        Save
                      </Button>
                      <Button variant="quiet" onClick={() => setRenaming(null)}>
                        Cancel
                      </Button>
                    </form>
                  ) : (
                    <strong>{r.name || 'Untitled recording'}</strong>
                  )}
                  {rowError?.id === r.id && <StatusLine tone="problem">{rowError.text}</StatusLine>}
                </td>
                <td>{new Date(r.created_at).toLocaleString()}</td>
                <td>
                  {formatDuration(r.duration_s)} · {formatRate(r.sample_rate_hz)}
                  <div className="muted small">
                    {formatBytes(r.size_bytes)} ·{' '}
                    <a href={recordingUrl(r.id, 'audio')} download>
                      audio
                    </a>
                  </div>
                </td>
                <td className="recordings__status">
                  <span data-testid="recording-status">{describeProgress(r)}</span>
                  {r.status === 'queued' || r.status === 'decoding' ? (
                    <ProgressBar label={`decoding of ${r.name || r.id}`} value={r.progress} />
                  ) : null}
                </td>
                <td>
                  {r.status === 'done' ? (
                    <>
                      {r.frame_count ?? '?'}{' '}
                      <a href={recordingUrl(r.id, 'frames.csv')} download>
                        frames.csv
                      </a>
                    </>
                  ) : (
                    '–'
                  )}
                </td>
                <td className="recordings__actions">
                  <Button onClick={() => void openInSession(r)}>Open in a new session</Button>
                  <Button onClick={() => setRenaming({ id: r.id, name: r.name })}>Rename</Button>
                  {confirming === r.id ? (
                    <>
                      <Button variant="danger" onClick={() => void remove(r.id)}>
                        Delete for good
                      </Button>
                      <Button variant="quiet" onClick={() => setConfirming(null)}>
                        Keep it
                      </Button>
                    </>
                  ) : (
                    <Button variant="quiet" onClick={() => setConfirming(r.id)}>
                      Delete
                    </Button>
                  )}
                </td>
              </tr>
            ))}
          </tbody>
        </table>
      ) : null}
      {items && count > items.length ? (
        <p className="muted">
          Showing the newest {items.length} of {count}.
        </p>
      ) : null}
    </section>
  );
}

/** The workspace link onto the clipboard, and what to tell the user: browsers give pages the
 * clipboard only over https or on localhost, so on a studio server reached over plain http
 * the copy is refused and the link is there to select by hand. */
async function copyLink(): Promise<{ ok: boolean; text: string }> {
  try {
    if (!navigator.clipboard) throw new Error('no clipboard');
    await navigator.clipboard.writeText(workspaceLink());
    return { ok: true, text: 'Copied: paste it to your team (it opens this workspace).' };
  } catch {
    return {
      ok: false,
      text: 'This browser did not let the page copy (it allows it on https or localhost only): select the link above and copy it.',
    };
  }
}
