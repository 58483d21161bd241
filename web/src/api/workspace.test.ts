import { beforeEach, describe, expect, it, vi } from 'vitest';
import {
  adoptWorkspaceFromPath,
  ensureWorkspace,
  setWorkspace,
  storedWorkspace,
  workspaceLinkRefused,
  workspacePath,
} from './workspace';

const TOKEN = 'A'.repeat(43);

function answer(status: number, body: unknown = {}): Response {
  return new Response(JSON.stringify(body), { status });
}

describe('workspace', () => {
  beforeEach(() => setWorkspace(''));

  it('adopts the token of a /w/<token> link and goes to the recordings', async () => {
    const known = vi.fn(async () => answer(200));
    const ask = known as unknown as typeof fetch;
    expect(await adoptWorkspaceFromPath(`/w/${TOKEN}`, ask)).toBe('/recordings');
    expect(known).toHaveBeenCalledWith(`/api/w/${TOKEN}`);
    expect(storedWorkspace()).toBe(TOKEN);
    expect(workspaceLinkRefused()).toBe(false);
    expect(workspacePath('/recordings')).toBe(`/api/w/${TOKEN}/recordings`);
    expect(await adoptWorkspaceFromPath('/recordings', ask)).toBeNull();
    expect(await adoptWorkspaceFromPath('/w/short', ask)).toBeNull();
  });

  it('keeps its own workspace when a link names one the server does not know', async () => {
    setWorkspace(TOKEN);
    const unknown = vi.fn(async () => answer(404, { detail: 'unknown workspace' }));
    const cut = `/w/${'C'.repeat(30)}`; // a link cut short in a message
    expect(await adoptWorkspaceFromPath(cut, unknown as unknown as typeof fetch)).toBe(
      '/recordings',
    );
    expect(storedWorkspace()).toBe(TOKEN); // not replaced, so not lost
    expect(workspaceLinkRefused()).toBe(true);
    // the server away: the link is taken as given
    const away = vi.fn(async () => Promise.reject(new TypeError('Failed to fetch')));
    await adoptWorkspaceFromPath(`/w/${'D'.repeat(43)}`, away as unknown as typeof fetch);
    expect(storedWorkspace()).toBe('D'.repeat(43));
  });

  it('makes a workspace on the first start and keeps a known one', async () => {
    const made = vi.fn(async () => answer(201, { token: TOKEN }));
    expect(await ensureWorkspace(made as unknown as typeof fetch)).toBe(TOKEN);
    expect(made).toHaveBeenCalledWith(
      '/api/workspaces',
      expect.objectContaining({ method: 'POST' }),
    );
    const known = vi.fn(async () => answer(200));
    expect(await ensureWorkspace(known as unknown as typeof fetch)).toBe(TOKEN);
    expect(known).toHaveBeenCalledTimes(1); // only the check, no new workspace
  });

  it('replaces a workspace the server no longer knows', async () => {
    setWorkspace(TOKEN);
    const other = 'B'.repeat(43);
    const calls = vi
      .fn()
      .mockResolvedValueOnce(answer(404, { detail: 'unknown' }))
      .mockResolvedValueOnce(answer(201, { token: other }));
    expect(await ensureWorkspace(calls as unknown as typeof fetch)).toBe(other);
    expect(storedWorkspace()).toBe(other);
  });
});
