/**
 * Typed access to the server's API: paths and bodies come from shared/openapi.json through the
 * generated schema.d.ts, so a renamed field fails `npm run typecheck`, not a page at runtime.
 */
import createClient from 'openapi-fetch';
import type { components, paths } from './schema';
import { workspacePath } from './workspace';

export type RecordingPublic = components['schemas']['RecordingPublic'];
export type RecordingStatus = RecordingPublic['status'];
/** One server-sent event of /api/recordings/{id}/events (its data; not in the spec's schemas). */
export interface JobEvent {
  status: RecordingStatus;
  progress: number; // 0..1
  error: string | null;
}

export const api = createClient<paths>({ baseUrl: '' });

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

/** A recording's file or event stream in the current workspace. */
export function recordingUrl(id: string, what: 'audio' | 'frames.csv' | 'frames.bin' | 'events') {
  return workspacePath(`/recordings/${encodeURIComponent(id)}/${what}`);
}
