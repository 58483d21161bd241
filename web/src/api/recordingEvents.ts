/**
 * A recording's decode progress, live: the server-sent events of
 * /api/recordings/{id}/events (`progress`, then `done` or `failed`, data: JobEvent JSON).
 */
import { recordingUrl, type JobEvent } from './client';

export type Unwatch = () => void;

/** Calls `onEvent` for every event until the decode ends; returns a function that stops it. */
export function watchRecording(id: string, onEvent: (event: JobEvent) => void): Unwatch {
  const source = new EventSource(recordingUrl(id, 'events'));
  const handle = (message: MessageEvent<string>) => {
    let event: JobEvent;
    try {
      event = JSON.parse(message.data) as JobEvent;
    } catch {
      return;
    }
    onEvent(event);
    if (event.status === 'done' || event.status === 'failed') source.close();
  };
  source.addEventListener('progress', handle);
  source.addEventListener('done', handle);
  source.addEventListener('failed', handle);
  // On a network error EventSource reconnects by itself (the server says retry: 2000).
  return () => source.close();
}

/** "decoding 42 %", "queued", "done", "failed: ...", or the job's note when it decodes a take
 * again ("decoding again with the board's new profile (42 %)"). */
export function describeProgress(
  event: Pick<JobEvent, 'status' | 'progress' | 'error' | 'note'>,
): string {
  const percent = `${Math.round(event.progress * 100)} %`;
  switch (event.status) {
    case 'queued':
      return event.note ? `${event.note} (queued)` : 'queued for decoding';
    case 'decoding':
      return event.note ? `${event.note} (${percent})` : `decoding ${percent}`;
    case 'done':
      return 'decoded';
    case 'failed':
      return `decoding failed: ${event.error ?? 'no reason given'}`;
  }
}
