/**
 * The demo offer: a ready session made from simulator recordings (the mounting calibration,
 * then a slow arm wave), so a new user sees the method work without the board.
 */
import { useEffect, useState } from 'react';
import { useNavigate } from 'react-router-dom';
import { createDemo, demoInfo, listWorkspaceSessions, type DemoInfo } from '../api/client';
import { Button } from './kit/kit';
import './session.css';

export function DemoPage() {
  const [info, setInfo] = useState<DemoInfo | null>(null);
  const [error, setError] = useState<string | null>(null);
  const [busy, setBusy] = useState(false);
  const [links, setLinks] = useState<{ edit: string; view: string } | null>(null);
  const navigate = useNavigate();

  useEffect(() => {
    demoInfo().then(setInfo, (e: unknown) => setError(e instanceof Error ? e.message : String(e)));
  }, []);

  const [mine, setMine] = useState<string | null>(null);
  useEffect(() => {
    // one demo per visitor unless they ask for another: the workspace's last changed demo
    // session (the server lists it, so every browser holding the workspace finds it)
    listWorkspaceSessions().then(
      (rows) => setMine(rows.find((r) => r.demo && r.edit_token)?.edit_token ?? null),
      () => setMine(null), // the offer then makes a new one
    );
  }, []);

  const open = async (another = false) => {
    setBusy(true);
    setError(null);
    if (mine && !another) {
      navigate(`/s/${mine}`);
      return;
    }
    try {
      const made = await createDemo();
      setLinks({ edit: `/s/${made.edit_token}`, view: `/s/${made.view_token}` });
      navigate(`/s/${made.edit_token}`);
    } catch (e) {
      setError(e instanceof Error ? e.message : String(e));
    } finally {
      setBusy(false);
    }
  };

  return (
    <section className="demo-offer">
      <h2>{info?.first_start ? 'New here? Try the demo' : 'The demo session'}</h2>
      <p>
        {info?.description ??
          'Simulated recordings: the mounting calibration, then a slow arm wave.'}{' '}
        It is your own copy: play it, drag the green twist rings, share it.
      </p>
      {info && !info.available && (
        <p className="session__error">The demo is not installed on this server.</p>
      )}
      <Button disabled={busy || !info?.available} onClick={() => void open()}>
        {busy ? 'Making the demo session…' : mine ? 'Open your demo session' : 'Open the demo'}
      </Button>
      {mine && (
        <Button disabled={busy} onClick={() => void open(true)}>
          Make another copy
        </Button>
      )}
      {links && (
        <p>
          Edit link: <a href={links.edit}>{links.edit}</a> · View link:{' '}
          <a href={links.view}>{links.view}</a>
        </p>
      )}
      {error && (
        <p className="session__error" role="alert">
          {error}
        </p>
      )}
    </section>
  );
}

/**
 * A one-line offer for other pages (e.g. the home page): on a first start (no session yet),
 * "New here? Open the demo session". Renders nothing otherwise.
 */
export function DemoOffer() {
  const [info, setInfo] = useState<DemoInfo | null>(null);
  useEffect(() => {
    demoInfo().then(setInfo, () => setInfo(null));
  }, []);
  if (!info?.available || !info.first_start) return null;
  return (
    <p className="demo-offer" data-testid="demo-offer">
      New here? <a href="/demo">Open the demo session</a>: the whole method on simulated recordings,
      no board needed.
    </p>
  );
}
