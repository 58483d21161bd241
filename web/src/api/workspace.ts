/**
 * The workspace this browser works in: its token is the capability for every recording,
 * upload, range calibration and session the server keeps for it (README: "Sharing a
 * workspace"). The first start makes one (POST /api/workspaces) and keeps the token in
 * localStorage; opening a workspace link (`/w/<token>`) adopts that workspace instead.
 * Nobody copies tokens by hand: the app sends it in the paths of its requests.
 */

const KEY = 'accmocap.workspace';
const LINK_PATH = /^\/w\/([A-Za-z0-9_-]{16,128})\/?$/;

let memory: string | null = null; // when localStorage is unavailable (private mode, tests)

function storage(): Storage | null {
  try {
    return typeof localStorage === 'undefined' ? null : localStorage;
  } catch {
    return null;
  }
}

export function storedWorkspace(): string | null {
  return storage()?.getItem(KEY) ?? memory;
}

export function setWorkspace(token: string): void {
  memory = token;
  storage()?.setItem(KEY, token);
}

/** The current workspace's token (ensureWorkspace ran at start; '' if it could not). */
export function workspaceToken(): string {
  return storedWorkspace() ?? '';
}

/** `/api/w/<token><path>`: a path of the current workspace's API. */
export function workspacePath(path: string): string {
  return `/api/w/${encodeURIComponent(workspaceToken())}${path}`;
}

/** The link that shares this workspace with a colleague (whoever opens it has it all). */
export function workspaceLink(origin = window.location.origin): string {
  return `${origin}/w/${workspaceToken()}`;
}

let refusedLink = false;

/** True when this page was opened from a workspace link the server does not know (the browser
 *  kept its own workspace); the recordings page says so. */
export function workspaceLinkRefused(): boolean {
  return refusedLink;
}

/**
 * On `/w/<token>`: keep that workspace and return the page to go to; else null. A link the
 * server does not know (cut short in a message, mistyped, or its workspace deleted) is not
 * adopted: taking it would drop this browser's own workspace for a new, empty one. When the
 * server cannot be asked, the link is kept as given (ensureWorkspace keeps it too).
 */
export async function adoptWorkspaceFromPath(
  pathname: string,
  fetchFn: typeof fetch = fetch,
): Promise<string | null> {
  const m = LINK_PATH.exec(pathname);
  if (!m?.[1]) return null;
  const r = await fetchFn(`/api/w/${encodeURIComponent(m[1])}`).catch(() => null);
  if (r?.status === 404) refusedLink = true;
  else setWorkspace(m[1]);
  return '/recordings';
}

/**
 * The workspace to use: the stored one if the server knows it, else a new one. Resolves to
 * the token; rejects only when the server cannot be reached (pages then say so themselves).
 */
export async function ensureWorkspace(fetchFn: typeof fetch = fetch): Promise<string> {
  const stored = storedWorkspace();
  if (stored) {
    const r = await fetchFn(`/api/w/${encodeURIComponent(stored)}`);
    if (r.ok) return stored;
    if (r.status !== 404) return stored; // a busy server: keep it, do not fork a new one
  }
  const r = await fetchFn('/api/workspaces', {
    method: 'POST',
    headers: { 'Content-Type': 'application/json' },
    body: JSON.stringify({ name: '' }),
  });
  if (!r.ok) throw new Error(`the server could not make a workspace (HTTP ${r.status})`);
  const { token } = (await r.json()) as { token: string };
  setWorkspace(token);
  return token;
}
