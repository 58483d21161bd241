import { describe, expect, it } from 'vitest';
import { finishUnfinished, isRetryable, serverDetail, type UnfinishedCapture } from './liveUpload';

const take: UnfinishedCapture = {
  url: '/api/uploads/abc',
  name: 'Live take',
  startedAt: '2026-12-13T02:00:00Z',
  sampleRateHz: 44100,
};

/** A stand-in for the tus server: records the requests, answers like server/accmocap/api/routes/uploads.py. */
function tusServer(offset: number) {
  const requests: { method: string; headers: Record<string, string> }[] = [];
  const fetchFn = (async (_url: string, init?: RequestInit) => {
    const headers = (init?.headers ?? {}) as Record<string, string>;
    requests.push({ method: init?.method ?? 'GET', headers });
    if (init?.method === 'HEAD') {
      return new Response(null, {
        status: 200,
        headers: { 'Upload-Offset': String(offset), 'Upload-Defer-Length': '1' },
      });
    }
    return new Response(null, {
      status: 204,
      headers: { 'Upload-Offset': String(offset), 'Accmocap-Recording-Id': 'rec1' },
    });
  }) as typeof fetch;
  return { requests, fetchFn };
}

describe('finishing a take a closed tab left behind', () => {
  it('declares what the server has as the length, with an empty PATCH', async () => {
    const server = tusServer(44 + 4 * 44100 * 3);
    await expect(finishUnfinished(take, server.fetchFn)).resolves.toBe('rec1');
    expect(server.requests.map((r) => r.method)).toEqual(['HEAD', 'PATCH']);
    expect(server.requests[1]?.headers).toMatchObject({
      'Tus-Resumable': '1.0.0',
      'Upload-Offset': String(44 + 4 * 44100 * 3),
      'Upload-Length': String(44 + 4 * 44100 * 3),
      'Content-Type': 'application/offset+octet-stream',
    });
  });

  it('says so when the server is away or no longer has the take', async () => {
    const down = (async () => {
      throw new TypeError('Failed to fetch');
    }) as typeof fetch;
    await expect(finishUnfinished(take, down)).rejects.toThrow(
      'the server is unreachable: try again when it answers',
    );
    const gone = (async () => new Response(null, { status: 404 })) as typeof fetch;
    await expect(finishUnfinished(take, gone)).rejects.toThrow(
      'the server no longer has this take',
    );
  });
});

describe('upload errors', () => {
  const withStatus = (status: number) =>
    Object.assign(new Error('x'), {
      originalResponse: { getStatus: () => status, getBody: () => '' },
    }) as never;

  it('retries a lost connection, a busy or out-of-step server, never a refusal', () => {
    expect(isRetryable(new Error('network'))).toBe(true);
    expect(isRetryable(withStatus(0))).toBe(true);
    expect(isRetryable(withStatus(503))).toBe(true);
    expect(isRetryable(withStatus(409))).toBe(true);
    expect(isRetryable(withStatus(423))).toBe(true);
    expect(isRetryable(withStatus(422))).toBe(false);
    expect(isRetryable(withStatus(413))).toBe(false);
  });

  it("reads the server's detail", () => {
    expect(serverDetail('{"detail": "the recording has 1 channel(s)"}')).toBe(
      'the recording has 1 channel(s)',
    );
    expect(serverDetail('<html>')).toBeNull();
    expect(serverDetail('')).toBeNull();
  });
});
