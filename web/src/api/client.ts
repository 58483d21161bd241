/**
 * Typed access to the server's API, the web's only client: paths and bodies come from
 * shared/openapi.json through the generated schema.d.ts, so a renamed field fails
 * `npm run typecheck`, not a page at runtime. Pages call the functions below (or `api`), never
 * `fetch`; a failure is thrown as ApiError with the server's one-sentence `detail`.
 */
import createClient from 'openapi-fetch';
import type { SensorRangeJson } from '../mocap/rangeCal';
import type { SessionDoc } from '../session/document';
import { parseFrames, type Frames } from '../session/framesBinary';
import type { components, paths } from './schema';
import { workspacePath, workspaceToken } from './workspace';

export type RecordingPublic = components['schemas']['RecordingPublic'];
export type RecordingStatus = RecordingPublic['status'];
/** One server-sent event of /api/recordings/{id}/events (its data; not in the spec's schemas). */
export interface JobEvent {
  status: RecordingStatus;
  progress: number; // 0..1
  error: string | null;
  note?: string | null; // beside a job that decodes the take again: why
}

export const api = createClient<paths>({
  // the page's own server (an absolute base, so it also works outside a browser, in tests)
  baseUrl: globalThis.location?.origin ?? 'http://localhost',
  // looked up per call, not once: tests (and a service worker) may replace fetch
  fetch: (request: Request) => globalThis.fetch(request),
});

/** An API failure as one sentence: the server's `detail`, or why the server did not answer. */
export function apiErrorText(error: unknown, response?: Response): string {
  if (error && typeof error === 'object' && 'detail' in error) {
    const detail = (error as { detail: unknown }).detail;
    if (typeof detail === 'string') return detail;
    if (Array.isArray(detail)) return 'the server refused the request (invalid parameters)';
  }
  if (response) return `the server answered HTTP ${response.status}`;
  return 'the server is unreachable: is `accmocap serve` running?';
}

/**
 * The link the session page was opened with: its recordings, frames and range calibrations
 * are read through it (`/api/s/<token>/...`, exactly the recordings the session uses), so a
 * view link works in a browser that holds no workspace. A recording the page has just added
 * (a live take) is not in the saved document yet: through an edit link its status is read from
 * the session's workspace (`/api/s/<token>/workspace/...`), else from the browser's workspace.
 */
let sessionLink: string | null = null;
let sessionAccess: 'edit' | 'view' | null = null;

/** The workspace's path parameter (ensureWorkspace ran at start). */
function ws(): { workspace_token: string } {
  return { workspace_token: workspaceToken() };
}

/**
 * Through the session's link first. A 404 there (not in the saved document yet) falls back,
 * for an edit link, to the session's workspace through the link (`viaEditLink`, where the
 * call has one: the browser's own workspace may be another), else to the browser's workspace,
 * when it holds one.
 */
async function scoped<T>(
  viaLink: (token: string) => Promise<Answer<T>>,
  viaWorkspace: () => Promise<Answer<T>>,
  viaEditLink?: (token: string) => Promise<Answer<T>>,
): Promise<{ data: T; response: Response }> {
  if (sessionLink) {
    try {
      return await ok(viaLink(sessionLink));
    } catch (e) {
      if (!(e instanceof ApiError && e.status === 404)) throw e;
      if (viaEditLink && sessionAccess === 'edit') return ok(viaEditLink(sessionLink));
      if (!workspaceToken()) throw e;
    }
  }
  return ok(viaWorkspace());
}

let ownWorkspace: { token: string; id: Promise<string | null> } | null = null;

/** The id of the browser's own workspace (null: it holds none, or the server did not answer),
 *  asked once per workspace: a page compares it with a session's `workspace_id`. */
export function ownWorkspaceId(): Promise<string | null> {
  const token = workspaceToken();
  if (!token) return Promise.resolve(null);
  if (ownWorkspace?.token !== token) {
    const params = { path: { workspace_token: token } };
    const id = api.GET('/api/w/{workspace_token}', { params }).then(
      ({ data }) => data?.id ?? null,
      () => null,
    );
    ownWorkspace = { token, id };
  }
  return ownWorkspace.id;
}

/** Whether the browser's own workspace is the session's (an edit link alone reaches only the
 *  session's takes; the workspace holder reaches every recording of it). */
export async function holdsSessionWorkspace(session: { workspace_id?: string | null }) {
  if (!session.workspace_id) return false;
  return (await ownWorkspaceId()) === session.workspace_id;
}

/** A recording's file or event stream in the current workspace. */
export function recordingUrl(id: string, what: 'audio' | 'frames.csv' | 'frames.bin' | 'events') {
  return workspacePath(`/recordings/${encodeURIComponent(id)}/${what}`);
}

type Schemas = components['schemas'];
export type SessionPublic = Schemas['SessionPublic'];
export type SessionCreated = Schemas['SessionCreated'];
export type DemoInfo = Schemas['DemoInfo'];
export type DemoCreated = Schemas['DemoCreated'];
export type LinkCreated = Schemas['LinkCreated'];
export type RangeCalibrationPublic = Schemas['RangeCalibrationPublic'];
export type Position = NonNullable<Schemas['RangeCalibrationCreate']['position']>;

/** An API call that failed: HTTP status (0: no answer), the server's sentence, its ETag. */
export class ApiError extends Error {
  constructor(
    readonly status: number,
    message: string,
    readonly etag: string | null = null,
  ) {
    super(message);
  }
}

interface Answer<T> {
  data?: T;
  error?: unknown;
  response: Response;
}

/** The answer's data, or an ApiError saying why there is none. */
async function ok<T>(call: Promise<Answer<T>>): Promise<{ data: T; response: Response }> {
  let answer: Answer<T>;
  try {
    answer = await call;
  } catch (e) {
    throw new ApiError(0, apiErrorText(e));
  }
  const { data, error, response } = answer;
  if (!response.ok || data === undefined) {
    throw new ApiError(
      response.status,
      apiErrorText(error, response),
      response.headers.get('ETag'),
    );
  }
  return { data, response };
}

// -- sessions -----------------------------------------------------------------------------
/** A session as read (or saved), with the ETag a save must send as If-Match. */
export interface LoadedSession extends Omit<SessionPublic, 'document'> {
  document: SessionDoc;
  etag: string;
}

function loaded(
  data: Omit<SessionPublic, 'document'> & { document: unknown },
  response: Response,
): LoadedSession {
  // openapi-fetch widens the schema's tuples ([x, y, z]) to arrays in `data`: the same JSON
  const document = data.document as SessionDoc;
  return { ...data, document, etag: response.headers.get('ETag') ?? `"${data.version}"` };
}

export async function loadSession(token: string): Promise<LoadedSession> {
  sessionLink = token;
  sessionAccess = null;
  const { data, response } = await ok(api.GET('/api/s/{token}', { params: { path: { token } } }));
  if (sessionLink === token) sessionAccess = data.access;
  return loaded(data, response);
}

/** PUT with If-Match; another editor's save first is an ApiError with status 412. */
export async function saveSession(
  token: string,
  document: SessionDoc,
  etag: string,
): Promise<LoadedSession> {
  const { data, response } = await ok(
    api.PUT('/api/s/{token}', {
      params: { path: { token }, header: { 'If-Match': etag } },
      body: { document },
    }),
  );
  return loaded(data, response);
}

export async function createSession(document: SessionDoc): Promise<SessionCreated> {
  const params = { path: ws() };
  return (await ok(api.POST('/api/w/{workspace_token}/sessions', { params, body: { document } })))
    .data;
}

/** Delete the session and all its links (an edit link's right). */
export async function deleteSession(token: string): Promise<void> {
  const { error, response } = await api.DELETE('/api/s/{token}', { params: { path: { token } } });
  if (!response.ok) throw new ApiError(response.status, apiErrorText(error, response));
}

/** A new view link of the session; its token is in this answer only. */
export async function createViewLink(token: string, label: string): Promise<LinkCreated> {
  const body = { access: 'view' as const, label };
  return (await ok(api.POST('/api/s/{token}/links', { params: { path: { token } }, body }))).data;
}

// -- the demo -----------------------------------------------------------------------------
export async function demoInfo(): Promise<DemoInfo> {
  return (await ok(api.GET('/api/w/{workspace_token}/demo', { params: { path: ws() } }))).data;
}

export async function createDemo(): Promise<DemoCreated> {
  // JSON, as a cross-site form cannot send it: the server refuses anything else
  const params = { path: ws() };
  return (await ok(api.POST('/api/w/{workspace_token}/demo', { params, body: {} }))).data;
}

// -- recordings ---------------------------------------------------------------------------
export async function listRecordings(limit = 200): Promise<RecordingPublic[]> {
  const params = { path: ws(), query: { limit } };
  return (await ok(api.GET('/api/w/{workspace_token}/recordings', { params }))).data.items;
}

/** Through a session's edit link: its workspace's recordings (the takes it may add), newest
 *  first; the browser's own workspace may be another one. */
export async function sessionWorkspaceRecordings(
  token: string,
  limit = 200,
): Promise<RecordingPublic[]> {
  const params = { path: { token }, query: { limit } };
  return (await ok(api.GET('/api/s/{token}/workspace/recordings', { params }))).data.items;
}

/** The recordings the open session uses, in one request (none without a session link). */
export async function sessionRecordings(): Promise<RecordingPublic[]> {
  if (!sessionLink) return [];
  const token = sessionLink;
  return (await ok(api.GET('/api/s/{token}/recordings', { params: { path: { token } } }))).data
    .items;
}

export async function recordingStatus(id: string): Promise<RecordingPublic> {
  const recording_id = id;
  return (
    await scoped(
      (token) =>
        api.GET('/api/s/{token}/recordings/{recording_id}', {
          params: { path: { token, recording_id } },
        }),
      () =>
        api.GET('/api/w/{workspace_token}/recordings/{recording_id}', {
          params: { path: { ...ws(), recording_id } },
        }),
      // a take just added (a live one) before the autosave: the session's workspace
      (token) =>
        api.GET('/api/s/{token}/workspace/recordings/{recording_id}', {
          params: { path: { token, recording_id } },
        }),
    )
  ).data;
}

const RECORDING = '/api/w/{workspace_token}/recordings/{recording_id}' as const;

export async function renameRecording(id: string, name: string): Promise<RecordingPublic> {
  const params = { path: { ...ws(), recording_id: id } };
  return (await ok(api.PATCH(RECORDING, { params, body: { name } }))).data;
}

/**
 * Rename one of the session's workspace's recordings through its edit link (the Takes panel: the
 * page may be opened by the edit link alone, from another browser's workspace).
 */
export async function renameSessionTake(
  token: string,
  id: string,
  name: string,
): Promise<RecordingPublic> {
  const params = { path: { token, recording_id: id } };
  return (
    await ok(
      api.PATCH('/api/s/{token}/workspace/recordings/{recording_id}', { params, body: { name } }),
    )
  ).data;
}

/** Which physical sensor (serial) sat at each of the board's positions for this recording. */
export async function setRecordingSensors(
  id: string,
  sensors: Partial<Record<Position, string>>,
): Promise<RecordingPublic> {
  const params = { path: { ...ws(), recording_id: id } };
  return (await ok(api.PATCH(RECORDING, { params, body: { sensors } }))).data;
}

export async function deleteRecording(id: string): Promise<void> {
  const params = { path: { ...ws(), recording_id: id } };
  const { error, response } = await api.DELETE(RECORDING, { params });
  if (!response.ok) throw new ApiError(response.status, apiErrorText(error, response));
}

/** Polls until the recording is decoded (or failed), reporting progress. */
export async function waitDecoded(
  id: string,
  onProgress: (r: RecordingPublic) => void,
  signal?: AbortSignal,
): Promise<RecordingPublic> {
  for (;;) {
    const r = await recordingStatus(id);
    onProgress(r);
    if (r.status === 'done') return r;
    if (r.status === 'failed') throw new ApiError(422, r.error ?? 'decoding failed');
    await new Promise((res) => setTimeout(res, 400));
    if (signal?.aborted) throw new ApiError(0, 'cancelled');
  }
}

/** A decoded recording's frames (shared/frames-binary.md); in g when `calibrated`. */
export async function loadFrames(id: string, calibrated = true): Promise<Frames> {
  return (await loadFramesRange(id, 0, null, calibrated)).frames;
}

/** A range of a recording's frames, and what the headers say about the whole take. */
export interface FramesRange {
  frames: Frames; // frames first .. first + frames.n − 1
  first: number;
  total: number; // frames in the recording
  lastT: number; // s, t of its last frame
}

/** Frames first .. first + count − 1 (count null: all the rest; shared/frames-binary.md). */
export async function loadFramesRange(
  id: string,
  first: number,
  count: number | null,
  calibrated = true,
): Promise<FramesRange> {
  const recording_id = id;
  const query = {
    ...(calibrated ? { calibrated } : {}),
    ...(first > 0 ? { first } : {}),
    ...(count !== null ? { count } : {}),
  };
  const { data, response } = await scoped(
    (token) =>
      api.GET('/api/s/{token}/recordings/{recording_id}/frames.bin', {
        params: { path: { token, recording_id }, query },
        parseAs: 'arrayBuffer',
      }),
    () =>
      api.GET('/api/w/{workspace_token}/recordings/{recording_id}/frames.bin', {
        params: { path: { ...ws(), recording_id }, query },
        parseAs: 'arrayBuffer',
      }),
  );
  const frames = parseFrames(data);
  const header = (name: string, fallback: number) => {
    const v = Number(response.headers.get(name) ?? NaN);
    return Number.isFinite(v) ? v : fallback;
  };
  const lastT = frames.n ? (frames.t[frames.n - 1] as number) : 0;
  return {
    frames,
    first: header('Accmocap-Frames-First', first),
    total: header('Accmocap-Frames-Total', first + frames.n),
    lastT: header('Accmocap-Frames-Last-T', lastT),
  };
}

// -- range calibrations -------------------------------------------------------------------
/** A sensor's newest range calibration, or null if it has none. On a session page it is the
 *  session's workspace's, through the link: none there is none (the browser's own workspace,
 *  when it is another one, does not calibrate this session's sensors). */
export async function rangeCalibration(serial: string): Promise<RangeCalibrationPublic | null> {
  try {
    const token = sessionLink;
    return (
      await ok(
        token
          ? api.GET('/api/s/{token}/sensors/{serial}/range-calibration', {
              params: { path: { token, serial } },
            })
          : api.GET('/api/w/{workspace_token}/sensors/{serial}/range-calibration', {
              params: { path: { ...ws(), serial } },
            }),
      )
    ).data;
  } catch (e) {
    if (e instanceof ApiError && e.status === 404) return null;
    throw e;
  }
}

/**
 * A stored range calibration as src/mocap/rangeCal.ts applies it (the server keeps one
 * sensor's entry of RangeCalibration.to_dict(); its schema is open, so it is named here).
 */
function sensorRangeOf(r: RangeCalibrationPublic): SensorRangeJson {
  return r.calibration as unknown as SensorRangeJson;
}

/** A sensor's newest range calibration as the maths applies it, or null if it has none. */
export async function sensorRange(serial: string): Promise<SensorRangeJson | null> {
  const r = await rangeCalibration(serial);
  return r ? sensorRangeOf(r) : null;
}

/** Fits a sensor's range calibration from a decoded sweep (its frames at `position`). */
export async function computeSensorRange(
  serial: string,
  recordingId: string,
  position: Position,
): Promise<SensorRangeJson> {
  // through the session's edit link when the sweep is in the session, else in the workspace
  const body = { recording_id: recordingId, position, method: 'ellipsoid' as const };
  return sensorRangeOf(
    (
      await scoped(
        (token) =>
          api.POST('/api/s/{token}/sensors/{serial}/range-calibration', {
            params: { path: { token, serial } },
            body,
          }),
        () =>
          api.POST('/api/w/{workspace_token}/sensors/{serial}/range-calibration', {
            params: { path: { ...ws(), serial } },
            body,
          }),
      )
    ).data,
  );
}

// -- boards (issue 12 item 1) -------------------------------------------------------------
export type BoardPublic = Schemas['BoardPublic'];
export type BoardCreate = Schemas['BoardCreate'];
export type BoardUpdate = Schemas['BoardUpdate'];
export type SessionSummary = Schemas['SessionSummary'];

/** The boards the page may choose from: the session's workspace's (through its link), else
 *  the current workspace's. */
export async function listBoards(): Promise<BoardPublic[]> {
  return (
    await scoped(
      (token) => api.GET('/api/s/{token}/boards', { params: { path: { token } } }),
      () => api.GET('/api/w/{workspace_token}/boards', { params: { path: ws() } }),
    )
  ).data.items;
}

/**
 * A new board. `editToken`: the link a session page was opened with: the board is made in the
 * session's workspace through it (the browser's own workspace may be another one); without it,
 * in the current workspace (/capture, /upload).
 */
export async function createBoard(
  body: BoardCreate,
  editToken: string | null = null,
): Promise<BoardPublic> {
  if (editToken) {
    const params = { path: { token: editToken } };
    return (await ok(api.POST('/api/s/{token}/workspace/boards', { params, body }))).data;
  }
  return (await ok(api.POST('/api/w/{workspace_token}/boards', { params: { path: ws() }, body })))
    .data;
}

/** A board changed (the fields given); `editToken` as for createBoard. */
export async function updateBoard(
  id: string,
  body: BoardUpdate,
  editToken: string | null = null,
): Promise<BoardPublic> {
  if (editToken) {
    const params = { path: { token: editToken, board_id: id } };
    return (await ok(api.PATCH('/api/s/{token}/workspace/boards/{board_id}', { params, body })))
      .data;
  }
  const params = { path: { ...ws(), board_id: id } };
  return (await ok(api.PATCH('/api/w/{workspace_token}/boards/{board_id}', { params, body }))).data;
}

export async function deleteBoard(id: string): Promise<void> {
  const params = { path: { ...ws(), board_id: id } };
  const { error, response } = await api.DELETE('/api/w/{workspace_token}/boards/{board_id}', {
    params,
  });
  if (!response.ok) throw new ApiError(response.status, apiErrorText(error, response));
}

/**
 * The board a recording was made with (null: none); it then knows its serials from it.
 * `editToken`: a session's edit link, for one of the session's takes: set in the session's
 * workspace through the link (the browser's own workspace may be another one).
 */
export async function setRecordingBoard(
  id: string,
  boardId: string | null,
  editToken: string | null = null,
): Promise<RecordingPublic> {
  if (editToken) {
    const params = { path: { token: editToken, recording_id: id } };
    return (
      await ok(
        api.PUT('/api/s/{token}/workspace/recordings/{recording_id}/board', {
          params,
          body: { board_id: boardId },
        }),
      )
    ).data;
  }
  const params = { path: { ...ws(), recording_id: id } };
  return (await ok(api.PATCH(RECORDING, { params, body: { board_id: boardId } }))).data;
}

// -- the workspace's sessions (issue 12 item 3) --------------------------------------------
export async function listWorkspaceSessions(): Promise<SessionSummary[]> {
  const params = { path: ws() };
  return (await ok(api.GET('/api/w/{workspace_token}/sessions', { params }))).data.items;
}

export async function renameWorkspaceSession(id: string, name: string): Promise<SessionSummary> {
  const params = { path: { ...ws(), session_id: id } };
  return (
    await ok(
      api.PATCH('/api/w/{workspace_token}/sessions/{session_id}', { params, body: { name } }),
    )
  ).data;
}

/** A new workspace edit link to a session whose listed one was revoked (the list never makes
 * one again by itself). */
export async function renewWorkspaceEditLink(id: string): Promise<SessionSummary> {
  const params = { path: { ...ws(), session_id: id } };
  return (
    await ok(api.POST('/api/w/{workspace_token}/sessions/{session_id}/edit-link', { params }))
  ).data;
}

export async function deleteWorkspaceSession(id: string): Promise<void> {
  const params = { path: { ...ws(), session_id: id } };
  const { error, response } = await api.DELETE('/api/w/{workspace_token}/sessions/{session_id}', {
    params,
  });
  if (!response.ok) throw new ApiError(response.status, apiErrorText(error, response));
}
