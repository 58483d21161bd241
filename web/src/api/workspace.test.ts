import { beforeEach, describe, expect, it, vi } from 'vitest';
import {
  adoptWorkspaceFromPath,
  ensureWorkspace,
  setWorkspace,
  storedWorkspace,
  workspacePath,
} from './workspace';

const TOKEN = 'A'.repeat(43);

function answer(status: number, body: unknown = {}): Response {
  return new Response(JSON.stringify(body), { status });
}

describe('workspace', () => {
  beforeEach(() => setWorkspace(''));

  it('adopts the token of a /w/<token> link and goes to the recordings', () => {
    expect(adoptWorkspaceFromPath(`/w/${TOKEN}`)).toBe('/recordings');
    expect(storedWorkspace()).toBe(TOKEN);
    expect(workspacePath('/recordings')).toBe(`/api/w/${TOKEN}/recordings`);
    expect(adoptWorkspaceFromPath('/recordings')).toBeNull();
    expect(adoptWorkspaceFromPath('/w/short')).toBeNull();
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
