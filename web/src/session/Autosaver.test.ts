import { afterEach, describe, expect, it, vi } from 'vitest';
import { Autosaver, type SaveState } from './Autosaver';
import { emptyDocument } from './document';

function reply(status: number, body: unknown, etag: string | null = null): Response {
  return new Response(JSON.stringify(body), {
    status,
    headers: etag ? { ETag: etag, 'Content-Type': 'application/json' } : {},
  });
}

afterEach(() => vi.unstubAllGlobals());

describe('Autosaver', () => {
  it('saves with If-Match on the last ETag and moves on to the new one', async () => {
    const calls: { ifMatch: string | null }[] = [];
    let version = 1;
    vi.stubGlobal('fetch', async (request: Request) => {
      calls.push({ ifMatch: request.headers.get('If-Match') });
      version++;
      return reply(200, { id: 'x', access: 'edit', version, document: {} }, `"${version}"`);
    });
    const states: SaveState[] = [];
    const saver = new Autosaver('tok', '"1"', (s) => states.push(s), 0);
    saver.change(emptyDocument('a'));
    await saver.flush();
    saver.change(emptyDocument('b'));
    await saver.flush();
    expect(calls.map((c) => c.ifMatch)).toEqual(['"1"', '"2"']);
    expect(states.at(-1)).toBe('saved');
  });

  it('shows a conflict and never overwrites: no further PUT after a 412', async () => {
    let puts = 0;
    vi.stubGlobal('fetch', async () => {
      puts++;
      return reply(412, { detail: 'the session changed since you read it' }, '"7"');
    });
    const states: SaveState[] = [];
    const saver = new Autosaver('tok', '"1"', (s) => states.push(s), 0);
    saver.change(emptyDocument('mine'));
    await saver.flush();
    expect(saver.state).toBe('conflict');
    expect(saver.message).toContain('changed since you read it');
    saver.change(emptyDocument('mine again'));
    await saver.flush();
    expect(puts).toBe(1);
    expect(states).toContain('conflict');
  });

  it('keeps the change after a network error and saves it on the next try', async () => {
    let n = 0;
    vi.stubGlobal('fetch', async () => {
      n++;
      if (n === 1) throw new TypeError('network down');
      return reply(200, { id: 'x', access: 'edit', version: 2, document: {} }, '"2"');
    });
    const saver = new Autosaver('tok', '"1"', () => undefined, 0);
    saver.change(emptyDocument('a'));
    await saver.flush();
    expect(saver.state).toBe('error');
    await saver.flush();
    expect(saver.state).toBe('saved');
    expect(n).toBe(2);
  });
});
