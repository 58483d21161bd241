/**
 * The workspace's sessions (issue 12, item 3): name, takes, last change, most recent first; open,
 * rename, delete. The server lists them (GET /api/w/{t}/sessions) with the workspace's own edit
 * link to each, so a session is never lost with its link: every browser holding the workspace
 * finds it here. A session whose listed link was revoked is listed without one (a revoked link
 * stays revoked) and offers "Make a new edit link".
 */
import { useCallback, useEffect, useState } from 'react';
import { Link } from 'react-router-dom';
import {
  deleteWorkspaceSession,
  listWorkspaceSessions,
  renameWorkspaceSession,
  renewWorkspaceEditLink,
  type SessionSummary,
} from '../api/client';
import { Button, Input } from './kit/kit';

function lastChange(iso: string): string {
  const d = new Date(iso);
  return Number.isNaN(d.getTime()) ? iso : d.toLocaleString();
}

export function SessionList({ limit }: { limit?: number }) {
  const [rows, setRows] = useState<SessionSummary[] | null>(null);
  const [loadError, setLoadError] = useState<string | null>(null);
  const [renaming, setRenaming] = useState<{ id: string; name: string } | null>(null);
  const [confirming, setConfirming] = useState<string | null>(null);
  const [errors, setErrors] = useState<Record<string, string>>({});

  const load = useCallback(async () => {
    try {
      setRows(await listWorkspaceSessions()); // the last changed first
      setLoadError(null);
    } catch (e) {
      setLoadError(e instanceof Error ? e.message : String(e));
    }
  }, []);

  useEffect(() => {
    void load();
  }, [load]);

  const fail = (id: string, e: unknown) =>
    setErrors((x) => ({ ...x, [id]: e instanceof Error ? e.message : String(e) }));

  const rename = async (row: SessionSummary, name: string) => {
    try {
      await renameWorkspaceSession(row.id, name);
      setRenaming(null);
      await load();
    } catch (e) {
      fail(row.id, e);
    }
  };

  const renew = async (row: SessionSummary) => {
    try {
      await renewWorkspaceEditLink(row.id);
      await load();
    } catch (e) {
      fail(row.id, e);
    }
  };

  const remove = async (row: SessionSummary) => {
    try {
      await deleteWorkspaceSession(row.id);
      setConfirming(null);
      await load();
    } catch (e) {
      fail(row.id, e);
    }
  };

  if (loadError)
    return (
      <p className="session__error" role="alert">
        The sessions could not be listed: {loadError}
      </p>
    );
  if (rows === null) return <p className="muted">Loading your sessions…</p>;
  if (!rows.length)
    return (
      <p className="muted" data-testid="no-sessions">
        No sessions in this workspace yet: make one below, or open the demo.
      </p>
    );
  const shown = limit ? rows.slice(0, limit) : rows;
  return (
    <table className="table" data-testid="sessions">
      <thead>
        <tr>
          <th>session</th>
          <th>takes</th>
          <th>last change</th>
          <th />
        </tr>
      </thead>
      <tbody>
        {shown.map((row) => {
          const name = row.name || 'Untitled session';
          const link = row.edit_token ? `/s/${row.edit_token}` : null;
          return (
            <tr key={row.id} data-session-name={name}>
              <td>
                {renaming?.id === row.id ? (
                  <form
                    className="session-list__rename"
                    onSubmit={(e) => {
                      e.preventDefault();
                      void rename(row, renaming.name);
                    }}
                  >
                    <Input
                      label={`new name of ${name}`}
                      hideLabel
                      value={renaming.name}
                      autoFocus
                      onChange={(e) => setRenaming({ id: row.id, name: e.target.value })}
                    />
                    <Button type="submit" variant="primary">
                      Save
                    </Button>
                    <Button variant="quiet" onClick={() => setRenaming(null)}>
                      Cancel
                    </Button>
                  </form>
                ) : link ? (
                  <Link to={link}>{name}</Link>
                ) : (
                  <>
                    {name}
                    <p className="muted small">
                      Its edit link from this list was revoked: make a new one to open it here.
                    </p>
                  </>
                )}
                {row.demo && <span className="muted small"> · demo</span>}
                {errors[row.id] && (
                  <p className="session__error" role="alert">
                    {errors[row.id]}
                  </p>
                )}
              </td>
              <td>{row.takes}</td>
              <td>{lastChange(row.updated_at)}</td>
              <td>
                {link ? (
                  <Link to={link}>Open</Link>
                ) : (
                  <Button onClick={() => void renew(row)}>Make a new edit link</Button>
                )}{' '}
                <Button variant="quiet" onClick={() => setRenaming({ id: row.id, name: row.name })}>
                  Rename
                </Button>{' '}
                {confirming === row.id ? (
                  <>
                    <Button variant="danger" onClick={() => void remove(row)}>
                      Delete “{name}” for good
                    </Button>{' '}
                    <Button variant="quiet" onClick={() => setConfirming(null)}>
                      Keep it
                    </Button>
                  </>
                ) : (
                  <Button variant="quiet" onClick={() => setConfirming(row.id)}>
                    Delete
                  </Button>
                )}
              </td>
            </tr>
          );
        })}
      </tbody>
    </table>
  );
}
