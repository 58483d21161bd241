/**
 * Every recording, upload and session lives in a workspace (its token is the capability). A
 * page makes its own on its first start and keeps the token in localStorage; a test that
 * talks to the API beside the page asks the page which workspace it is in.
 */
import type { APIRequestContext, Page } from '@playwright/test';

/** `/api/w/<token>` of the workspace the page works in. */
export async function workspaceOf(page: Page): Promise<string> {
  const token = await page.evaluate(() => localStorage.getItem('accmocap.workspace'));
  if (!token) throw new Error('the page holds no workspace');
  return `/api/w/${token}`;
}

/** A new workspace for API calls made without a page: `/api/w/<token>`. */
export async function newWorkspace(request: APIRequestContext): Promise<string> {
  const r = await request.post('/api/workspaces', { data: {} });
  if (r.status() !== 201) throw new Error(`no workspace: HTTP ${r.status()}`);
  return `/api/w/${((await r.json()) as { token: string }).token}`;
}
