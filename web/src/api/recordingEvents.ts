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

/** "decoding 42 %", "queued", "done", "failed: ..." */
export function describeProgress(event: Pick<JobEvent, 'status' | 'progress' | 'error'>): string {
  switch (event.status) {
    case 'queued':
      return 'queued for decoding';
    case 'decoding':
      return `decoding ${Math.round(event.progress * 100)} %`;
    case 'done':
      return 'decoded';
    case 'failed':
      return `decoding failed: ${event.error ?? 'no reason given'}`;
  }
}
