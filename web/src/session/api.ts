/**
 * A small fetch helper for what the session page needs (sessions with If-Match, the demo,
 * recordings and their binary frames). The typed client from shared/openapi.json (web/src/api)
 * was not there when this was written; these calls follow the same spec.
 */
import { workspacePath, workspaceToken } from '../api/workspace';
import { parseFrames, type Frames } from './framesBinary';
import type { SessionDoc } from './document';

/**
 * The link the session page was opened with: its recordings, frames and range calibrations
 * are read through it (`/api/s/<token>/...`, exactly the recordings the session uses), so a
 * view link works in a browser that holds no workspace. A recording the page has just added
 * (a live take) is not in the saved document yet: it is read from the workspace instead.
 */
let sessionLink: string | null = null;

function sessionPath(path: string): string | null {
  return sessionLink ? `/api/s/${encodeURIComponent(sessionLink)}${path}` : null;
}

/** GET through the session's link, then (404: not in the saved document yet) the workspace. */
async function scopedGet(path: string): Promise<Response> {
  const viaLink = sessionPath(path);
  if (viaLink) {
    const r = await fetch(viaLink);
    if (r.status !== 404 || !workspaceToken()) return r;
  }
  return fetch(workspacePath(path));
}

export class ApiError extends Error {
  constructor(
    readonly status: number,
    message: string,
    readonly etag: string | null = null,
  ) {
    super(message);
  }
}

async function fail(r: Response): Promise<never> {
  let detail = `${r.status} ${r.statusText}`;
  try {
    const body = (await r.json()) as { detail?: unknown };
    if (typeof body.detail === 'string') detail = body.detail;
  } catch {
    /* not JSON */
  }
  throw new ApiError(r.status, detail, r.headers.get('ETag'));
}

export interface LoadedSession {
  id: string;
  access: 'edit' | 'view';
  version: number;
  etag: string;
  document: SessionDoc;
}

export async function loadSession(token: string): Promise<LoadedSession> {
  sessionLink = token;
  const r = await fetch(`/api/s/${encodeURIComponent(token)}`);
  if (!r.ok) return fail(r);
  const body = (await r.json()) as Omit<LoadedSession, 'etag'>;
  return { ...body, etag: r.headers.get('ETag') ?? `"${body.version}"` };
}

/** PUT with If-Match; a 412 (someone else saved) is thrown as ApiError with status 412. */
export async function saveSession(
  token: string,
  document: SessionDoc,
  etag: string,
): Promise<LoadedSession> {
  const r = await fetch(`/api/s/${encodeURIComponent(token)}`, {
    method: 'PUT',
    headers: { 'Content-Type': 'application/json', 'If-Match': etag },
    body: JSON.stringify({ document }),
  });
  if (!r.ok) return fail(r);
  const body = (await r.json()) as Omit<LoadedSession, 'etag'>;
  return { ...body, etag: r.headers.get('ETag') ?? `"${body.version}"` };
}

export interface SessionCreated {
  id: string;
  edit_token: string;
  view_token: string;
}

export async function createSession(document: SessionDoc): Promise<SessionCreated> {
  const r = await fetch(workspacePath('/sessions'), {
    method: 'POST',
    headers: { 'Content-Type': 'application/json' },
    body: JSON.stringify({ document }),
  });
  if (!r.ok) return fail(r);
  return (await r.json()) as SessionCreated;
}

export interface DemoInfo {
  available: boolean;
  first_start: boolean;
  name: string;
  description: string;
}

export async function demoInfo(): Promise<DemoInfo> {
  const r = await fetch(workspacePath('/demo'));
  if (!r.ok) return fail(r);
  return (await r.json()) as DemoInfo;
}

export async function createDemo(): Promise<SessionCreated & { session_id: string }> {
  // JSON, as a cross-site form cannot send it: the server refuses anything else
  const r = await fetch(workspacePath('/demo'), {
    method: 'POST',
    headers: { 'Content-Type': 'application/json' },
    body: '{}',
  });
  if (!r.ok) return fail(r);
  const body = (await r.json()) as { session_id: string; edit_token: string; view_token: string };
  return { ...body, id: body.session_id };
}

/**
 * The calibration wizard: compute a sensor's range calibration from a sweep. Through the
 * session's edit link when the sweep is in the session, else in the workspace.
 */
export async function computeRangeCalibration(
  serial: string,
  recordingId: string,
  position: string,
): Promise<unknown> {
  const path = `/sensors/${encodeURIComponent(serial)}/range-calibration`;
  const init = {
    method: 'POST',
    headers: { 'Content-Type': 'application/json' },
    body: JSON.stringify({ recording_id: recordingId, position }),
  };
  const viaLink = sessionPath(path);
  let r = viaLink ? await fetch(viaLink, init) : null;
  if ((!r || r.status === 404) && workspaceToken()) r = await fetch(workspacePath(path), init);
  if (!r || !r.ok) return fail(r ?? new Response(null, { status: 404 }));
  return ((await r.json()) as { calibration: unknown }).calibration;
}

export interface RecordingStatus {
  id: string;
  name: string;
  status: 'queued' | 'decoding' | 'done' | 'failed';
  progress: number;
  error: string | null;
  duration_s: number;
  sensors: Record<string, string | null>;
}

export async function recordingStatus(id: string): Promise<RecordingStatus> {
  const r = await scopedGet(`/recordings/${encodeURIComponent(id)}`);
  if (!r.ok) return fail(r);
  return (await r.json()) as RecordingStatus;
}

/** Polls until the recording is decoded (or failed), reporting progress. */
export async function waitDecoded(
  id: string,
  onProgress: (s: RecordingStatus) => void,
  signal?: AbortSignal,
): Promise<RecordingStatus> {
  for (;;) {
    const s = await recordingStatus(id);
    onProgress(s);
    if (s.status === 'done') return s;
    if (s.status === 'failed') throw new ApiError(422, s.error ?? 'decoding failed');
    await new Promise((res) => setTimeout(res, 400));
    if (signal?.aborted) throw new ApiError(0, 'cancelled');
  }
}

export async function loadFrames(id: string, calibrated = true): Promise<Frames> {
  const q = calibrated ? '?calibrated=1' : '';
  const r = await scopedGet(`/recordings/${encodeURIComponent(id)}/frames.bin${q}`);
  if (!r.ok) return fail(r);
  return parseFrames(await r.arrayBuffer());
}

/** A sensor's newest range calibration, or null if it has none. */
export async function rangeCalibration(serial: string): Promise<unknown | null> {
  const r = await scopedGet(`/sensors/${encodeURIComponent(serial)}/range-calibration`);
  if (r.status === 404) return null;
  if (!r.ok) return fail(r);
  return ((await r.json()) as { calibration: unknown }).calibration;
}
