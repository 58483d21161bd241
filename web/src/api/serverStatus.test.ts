import { describe, expect, it } from 'vitest';
import { HEALTH_URL, fetchServerStatus } from './serverStatus';

function answering(status: number, body: string): typeof fetch {
  return async (url) => {
    expect(url).toBe(HEALTH_URL);
    return new Response(body, { status, headers: { 'Content-Type': 'application/json' } });
  };
}

describe('fetchServerStatus', () => {
  it('says "server: ok" and keeps the version when the server is healthy', async () => {
    const status = await fetchServerStatus(
      undefined,
      answering(200, '{"status": "ok", "version": "0.1.0"}'),
    );
    expect(status).toEqual({ state: 'ok', text: 'server: ok', version: '0.1.0' });
  });

  it('says the server is unreachable when the request fails', async () => {
    const failing: typeof fetch = () => Promise.reject(new TypeError('Failed to fetch'));
    const status = await fetchServerStatus(undefined, failing);
    expect(status.state).toBe('problem');
    expect(status.text).toBe('server: unreachable (is `accmocap serve` running?)');
  });

  it('names the HTTP status of a failed answer', async () => {
    const status = await fetchServerStatus(undefined, answering(503, '{}'));
    expect(status.text).toBe('server: answered HTTP 503 to /api/health');
  });

  it('reports a degraded status and a non-JSON answer plainly', async () => {
    expect(
      (await fetchServerStatus(undefined, answering(200, '{"status": "degraded"}'))).text,
    ).toBe('server: degraded');
    expect((await fetchServerStatus(undefined, answering(200, '<html>'))).text).toBe(
      'server: /api/health did not answer JSON',
    );
  });
});
