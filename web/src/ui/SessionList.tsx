/**
 * The visitor's sessions (issue 12, item 3): name, takes, last change, most recent first; open,
 * rename, delete. The links come from this browser's list (session/visitorSessions.ts), the
 * rest from the server; a link the server no longer knows leaves the list.
 */
import { useCallback, useEffect, useState } from 'react';
import { Link } from 'react-router-dom';
import {
  ApiError,
  deleteSession,
  loadSession,
  saveSession,
  type LoadedSession,
} from '../api/client';
import { forgetSession, visitorSessions } from '../session/visitorSessions';

interface Row {
  token: string;
  session: LoadedSession;
}

function lastChange(iso: string): string {
  const d = new Date(iso);
  return Number.isNaN(d.getTime()) ? iso : d.toLocaleString();
}

export function SessionList({ limit }: { limit?: number }) {
  const [rows, setRows] = useState<Row[] | null>(null);
  const [renaming, setRenaming] = useState<{ token: string; name: string } | null>(null);
  const [confirming, setConfirming] = useState<string | null>(null);
  const [errors, setErrors] = useState<Record<string, string>>({});

  const load = useCallback(async () => {
    const found = await Promise.all(
      visitorSessions().map(async ({ token }) => {
        try {
          return { token, session: await loadSession(token) };
        } catch (e) {
          if (e instanceof ApiError && e.status === 404) forgetSession(token);
          return null;
        }
      }),
    );
    const list = found.filter((r): r is Row => r !== null);
    list.sort((a, b) => b.session.updated_at.localeCompare(a.session.updated_at));
    setRows(list);
  }, []);

  useEffect(() => {
    void load();
  }, [load]);

  const fail = (token: string, e: unknown) =>
    setErrors((x) => ({ ...x, [token]: e instanceof Error ? e.message : String(e) }));

  const rename = async (row: Row, name: string) => {
    try {
      const doc = { ...row.session.document, name };
      await saveSession(row.token, doc, row.session.etag);
      setRenaming(null);
      await load();
    } catch (e) {
      fail(
        row.token,
        e instanceof ApiError && e.status === 412
          ? 'Someone saved this session meanwhile: reload the list and rename it again.'
          : e,
      );
    }
  };

  const remove = async (row: Row) => {
    try {
      await deleteSession(row.token);
      forgetSession(row.token);
      setConfirming(null);
      await load();
    } catch (e) {
      fail(row.token, e);
    }
  };

  if (rows === null) return <p className="muted">Loading your sessions…</p>;
  if (!rows.length)
    return (
      <p className="muted" data-testid="no-sessions">
        No sessions in this browser yet: make one below, or open the demo.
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
          const d = row.session.document;
          const name = d.name || 'Untitled session';
          return (
            <tr key={row.token} data-session-name={name}>
              <td>
                {renaming?.token === row.token ? (
                  <form
                    onSubmit={(e) => {
                      e.preventDefault();
                      void rename(row, renaming.name);
                    }}
                  >
                    <input
                      aria-label={`new name of ${name}`}
                      value={renaming.name}
                      autoFocus
                      onChange={(e) => setRenaming({ token: row.token, name: e.target.value })}
                    />{' '}
                    <button type="submit">Save</button>{' '}
                    <button type="button" onClick={() => setRenaming(null)}>
                      Cancel
                    </button>
                  </form>
                ) : (
                  <Link to={`/s/${row.token}`}>{name}</Link>
                )}
                {d.demo && <span className="muted small"> · demo</span>}
                {errors[row.token] && (
                  <p className="session__error" role="alert">
                    {errors[row.token]}
                  </p>
                )}
              </td>
              <td>{d.takes.length}</td>
              <td>{lastChange(row.session.updated_at)}</td>
              <td>
                <Link to={`/s/${row.token}`}>Open</Link>{' '}
                <button
                  type="button"
                  onClick={() => setRenaming({ token: row.token, name: d.name })}
                >
                  Rename
                </button>{' '}
                {confirming === row.token ? (
                  <>
                    <button type="button" onClick={() => void remove(row)}>
                      Delete “{name}” for good
                    </button>{' '}
                    <button type="button" onClick={() => setConfirming(null)}>
                      Keep it
                    </button>
                  </>
                ) : (
                  <button type="button" onClick={() => setConfirming(row.token)}>
                    Delete
                  </button>
                )}
              </td>
            </tr>
          );
        })}
      </tbody>
    </table>
  );
}
