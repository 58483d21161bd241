/**
 * The sessions this browser made or opened with an edit link (issue 12, item 3): a session is
 * reached only through its link, so the visitor's own list keeps the links; lose the list and
 * the links still work. Kept in localStorage, newest first; a server with workspaces lists a
 * workspace's sessions instead.
 */
const KEY = 'accmocap.sessions';
const MAX_SESSIONS = 200;

export interface VisitorSession {
  token: string; // the edit link's token
  demo: boolean; // made by "Open the demo"
  added_at: string; // ISO time this browser first saw it
}

type Store = Pick<Storage, 'getItem' | 'setItem'>;

function storage(): Store | null {
  try {
    return typeof localStorage === 'undefined' ? null : localStorage;
  } catch {
    return null; // storage disabled: the list is empty, links still work
  }
}

export function visitorSessions(store: Store | null = storage()): VisitorSession[] {
  try {
    const v: unknown = JSON.parse(store?.getItem(KEY) ?? '[]');
    return Array.isArray(v)
      ? v.filter(
          (s): s is VisitorSession =>
            typeof s === 'object' && s !== null && typeof (s as VisitorSession).token === 'string',
        )
      : [];
  } catch {
    return [];
  }
}

function write(list: VisitorSession[], store: Store | null): void {
  try {
    store?.setItem(KEY, JSON.stringify(list.slice(0, MAX_SESSIONS)));
  } catch {
    // full or disabled: the list is a convenience
  }
}

/** Remember an edit link (again: it moves to the top). */
export function rememberSession(
  token: string,
  demo = false,
  store: Store | null = storage(),
): void {
  const list = visitorSessions(store);
  const old = list.find((s) => s.token === token);
  const rest = list.filter((s) => s.token !== token);
  const entry = old ?? { token, demo, added_at: new Date().toISOString() };
  write([{ ...entry, demo: entry.demo || demo }, ...rest], store);
}

export function forgetSession(token: string, store: Store | null = storage()): void {
  write(
    visitorSessions(store).filter((s) => s.token !== token),
    store,
  );
}

/** The visitor's demo session, if they made one: "Open the demo" opens it again. */
export function visitorDemo(store: Store | null = storage()): string | null {
  return visitorSessions(store).find((s) => s.demo)?.token ?? null;
}
