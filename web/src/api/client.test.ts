import { afterEach, describe, expect, it, vi } from 'vitest';
import { emptyDocument } from '../session/document';
import {
  ApiError,
  apiErrorText,
  loadSession,
  recordingStatus,
  recordingUrl,
  saveSession,
  sensorRange,
  setRecordingBoard,
} from './client';

afterEach(() => vi.unstubAllGlobals());

function answer(status: number, body: unknown, headers: Record<string, string> = {}): Response {
  return new Response(JSON.stringify(body), {
    status,
    headers: { 'Content-Type': 'application/json', ...headers },
  });
}

describe('the one client, on the generated types', () => {
  it('reads a session with its ETag and saves with If-Match', async () => {
    const seen: string[] = [];
    vi.stubGlobal('fetch', async (request: Request) => {
      seen.push(
        `${request.method} ${new URL(request.url).pathname} ${request.headers.get('If-Match') ?? ''}`,
      );
      const document = emptyDocument('x');
      return answer(200, { id: 's', access: 'edit', version: 3, document }, { ETag: '"3"' });
    });
    const s = await loadSession('tok/1');
    expect(s.etag).toBe('"3"');
    expect(s.document.name).toBe('x');
    await saveSession('tok/1', s.document, s.etag);
    expect(seen).toEqual(['GET /api/s/tok%2F1 ', 'PUT /api/s/tok%2F1 "3"']);
  });

  it("throws the server's sentence, its status and ETag; a missing calibration is null", async () => {
    vi.stubGlobal('fetch', async (request: Request) =>
      request.method === 'PUT'
        ? answer(412, { detail: 'another editor saved first' }, { ETag: '"9"' })
        : answer(404, { detail: 'no range calibration' }),
    );
    const e = await saveSession('t', emptyDocument(), '"1"').catch((x: unknown) => x);
    expect(e).toBeInstanceOf(ApiError);
    expect(e).toMatchObject({ status: 412, message: 'another editor saved first', etag: '"9"' });
    expect(await sensorRange('A-1')).toBeNull();
  });
});
import { describeProgress } from './recordingEvents';
import { setWorkspace } from './workspace';

describe("a session's edit link reaches the session's workspace, not the browser's", () => {
  /** A server where the session's saved document does not hold recording `r` yet. */
  function server(access: 'edit' | 'view', seen: string[]) {
    vi.stubGlobal('fetch', async (request: Request) => {
      const path = new URL(request.url).pathname;
      seen.push(`${request.method} ${path}`);
      if (path === '/api/s/tok') {
        return answer(200, { id: 's', access, version: 1, document: emptyDocument('x') });
      }
      if (path === '/api/s/tok/recordings/r') return answer(404, { detail: 'no recording' });
      if (request.method === 'PUT') {
        const body = (await request.json()) as { board_id: string | null };
        return answer(200, { id: 'r', name: 'live', status: 'done', board_id: body.board_id });
      }
      return answer(200, { id: 'r', name: 'live', status: 'queued' });
    });
  }

  it("reads a live take's status before the autosave through the edit link", async () => {
    setWorkspace('mine');
    const seen: string[] = [];
    server('edit', seen);
    await loadSession('tok');
    expect((await recordingStatus('r')).status).toBe('queued');
    expect(seen).toEqual([
      'GET /api/s/tok',
      'GET /api/s/tok/recordings/r',
      'GET /api/s/tok/workspace/recordings/r',
    ]);
  });

  it("a view link's page still falls back to the browser's own workspace", async () => {
    setWorkspace('mine');
    const seen: string[] = [];
    server('view', seen);
    await loadSession('tok');
    await recordingStatus('r');
    expect(seen.slice(1)).toEqual(['GET /api/s/tok/recordings/r', 'GET /api/w/mine/recordings/r']);
  });

  it("sets a take's board through the edit link, or in the workspace without one", async () => {
    setWorkspace('mine');
    const seen: string[] = [];
    server('edit', seen);
    expect((await setRecordingBoard('r', 'b1', 'tok')).board_id).toBe('b1');
    expect(seen).toEqual(['PUT /api/s/tok/workspace/recordings/r/board']);
    await setRecordingBoard('r', null);
    expect(seen[1]).toBe('PATCH /api/w/mine/recordings/r');
  });
});

describe('API errors and progress, in words', () => {
  it("gives the server's own detail, or why there was no answer", () => {
    expect(apiErrorText({ detail: 'no recording "x": it may have been deleted' })).toBe(
      'no recording "x": it may have been deleted',
    );
    expect(apiErrorText(undefined, new Response(null, { status: 502 }))).toBe(
      'the server answered HTTP 502',
    );
    expect(apiErrorText(new TypeError('Failed to fetch'))).toBe(
      'the server is unreachable: is `accmocap serve` running?',
    );
  });

  it('says where a decode is', () => {
    expect(describeProgress({ status: 'queued', progress: 0, error: null })).toBe(
      'queued for decoding',
    );
    expect(describeProgress({ status: 'decoding', progress: 0.423, error: null })).toBe(
      'decoding 42 %',
    );
    expect(describeProgress({ status: 'done', progress: 1, error: null })).toBe('decoded');
    expect(
      describeProgress({
        status: 'failed',
        progress: 0.1,
        error: 'no sync signal on either channel',
      }),
    ).toBe('decoding failed: no sync signal on either channel');
    // a take decoded again after its board's profile changed says so
    const note = "decoding again with the board's new profile";
    expect(describeProgress({ status: 'queued', progress: 0, error: null, note })).toBe(
      `${note} (queued)`,
    );
    expect(describeProgress({ status: 'decoding', progress: 0.5, error: null, note })).toBe(
      `${note} (50 %)`,
    );
  });

  it('names recording resources safely, in the current workspace', () => {
    setWorkspace('tok_en-1');
    expect(recordingUrl('ab/c', 'frames.csv')).toBe('/api/w/tok_en-1/recordings/ab%2Fc/frames.csv');
  });
});
