/**
 * Timestamped comments on a session (server: accmocap/api/routes/comments.py): any link lists
 * and adds them, an edit link deletes them. Types from the generated schema.
 */
import type { components } from '../api/schema';

export type Comment = components['schemas']['Comment-Output'];
export type CommentCreate = components['schemas']['CommentCreate'];

async function detail(r: Response): Promise<string> {
  try {
    const body = (await r.json()) as { detail?: unknown };
    if (typeof body.detail === 'string') return body.detail;
  } catch {
    /* not JSON */
  }
  return `the server answered ${r.status} ${r.statusText}`;
}

const base = (token: string) => `/api/s/${encodeURIComponent(token)}/comments`;

export async function listComments(token: string): Promise<Comment[]> {
  const r = await fetch(base(token));
  if (!r.ok) throw new Error(await detail(r));
  return ((await r.json()) as { items: Comment[] }).items;
}

export async function addComment(token: string, body: CommentCreate): Promise<Comment> {
  const r = await fetch(base(token), {
    method: 'POST',
    headers: { 'Content-Type': 'application/json' },
    body: JSON.stringify(body),
  });
  if (!r.ok) throw new Error(await detail(r));
  return (await r.json()) as Comment;
}

export async function deleteComment(token: string, id: string): Promise<void> {
  const r = await fetch(`${base(token)}/${encodeURIComponent(id)}`, { method: 'DELETE' });
  if (!r.ok) throw new Error(await detail(r));
}

/** Comments by time on the take, then by when they were left. */
export function byTime(comments: readonly Comment[]): Comment[] {
  return [...comments].sort((x, y) => x.t_s - y.t_s || x.created_at.localeCompare(y.created_at));
}

/**
 * Whether two lists hold the same comments in the same order: the page's refresh every 20 s
 * keeps the list it has when nothing changed, so 500 comments are not laid out again and the
 * timeline's marks not redrawn (under a 4× throttle that cost the playing page a burst of late
 * frames every refresh).
 */
export function sameComments(a: readonly Comment[], b: readonly Comment[]): boolean {
  if (a.length !== b.length) return false;
  for (let i = 0; i < a.length; i++) {
    const x = a[i] as Comment;
    const y = b[i] as Comment;
    if (x.id !== y.id || x.t_s !== y.t_s || x.text !== y.text || x.author !== y.author) return false;
  }
  return true;
}
