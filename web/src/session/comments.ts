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
