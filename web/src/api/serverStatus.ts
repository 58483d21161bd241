/**
 * The server's health, as one line for a person: GET /api/health (served by `accmocap serve`).
 * Its own plain request, not the typed client: it must say something useful about any answer
 * (a proxy's HTML page, no JSON); the fetch function is an argument so it is testable.
 */

export type ServerStatus =
  | { state: 'checking'; text: string }
  | { state: 'ok'; text: string; version?: string }
  | { state: 'problem'; text: string };

export const HEALTH_URL = '/api/health';

export const CHECKING: ServerStatus = { state: 'checking', text: 'server: checking…' };

interface HealthBody {
  status?: unknown;
  version?: unknown;
}

export async function fetchServerStatus(
  signal?: AbortSignal,
  fetchFn: typeof fetch = (input, init) => globalThis.fetch(input, init),
): Promise<ServerStatus> {
  let response: Response;
  try {
    response = await fetchFn(HEALTH_URL, { signal, headers: { Accept: 'application/json' } });
  } catch (error) {
    if (signal?.aborted) throw error;
    return { state: 'problem', text: 'server: unreachable (is `accmocap serve` running?)' };
  }
  if (!response.ok) {
    return { state: 'problem', text: `server: answered HTTP ${response.status} to ${HEALTH_URL}` };
  }
  let body: HealthBody;
  try {
    body = (await response.json()) as HealthBody;
  } catch {
    return { state: 'problem', text: `server: ${HEALTH_URL} did not answer JSON` };
  }
  if (body?.status === 'ok') {
    return typeof body.version === 'string'
      ? { state: 'ok', text: 'server: ok', version: body.version }
      : { state: 'ok', text: 'server: ok' };
  }
  return { state: 'problem', text: `server: ${String(body?.status ?? 'no status in its answer')}` };
}
