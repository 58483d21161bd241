/**
 * Autosave of a session document: a change is PUT after a short pause, with If-Match on the
 * ETag it was based on. A 412 (another editor saved first) stops saving and reports a conflict;
 * nothing is ever overwritten silently. The user reloads (or keeps their copy open).
 */
import { ApiError, saveSession } from '../api/client';
import type { SessionDoc } from './document';

export type SaveState = 'saved' | 'pending' | 'saving' | 'conflict' | 'error';

export class Autosaver {
  state: SaveState = 'saved';
  message = '';
  private timer: ReturnType<typeof setTimeout> | null = null;
  private latest: SessionDoc | null = null;
  private inFlight: Promise<void> | null = null;

  constructor(
    private readonly token: string,
    private etag: string,
    private readonly onState: (state: SaveState, message: string) => void,
    private readonly delayMs = 600,
  ) {}

  /** The document changed: save it soon. */
  change(doc: SessionDoc): void {
    if (this.state === 'conflict') return;
    this.latest = doc;
    this.set('pending', '');
    if (this.timer) clearTimeout(this.timer);
    this.timer = setTimeout(() => void this.flush(), this.delayMs);
  }

  /** Save now (and wait for it). */
  async flush(): Promise<void> {
    if (this.timer) {
      clearTimeout(this.timer);
      this.timer = null;
    }
    if (this.inFlight) await this.inFlight;
    const doc = this.latest;
    if (!doc || this.state === 'conflict') return;
    this.latest = null;
    this.set('saving', '');
    this.inFlight = saveSession(this.token, doc, this.etag)
      .then((s) => {
        this.etag = s.etag;
        this.set(this.latest ? 'pending' : 'saved', '');
      })
      .catch((e: unknown) => {
        if (e instanceof ApiError && e.status === 412) {
          this.set('conflict', e.message);
        } else {
          this.latest ??= doc; // keep it for the next try
          this.set('error', e instanceof Error ? e.message : String(e));
        }
      })
      .finally(() => {
        this.inFlight = null;
      });
    await this.inFlight;
  }

  dispose(): void {
    if (this.timer) clearTimeout(this.timer);
    this.timer = null;
  }

  private set(state: SaveState, message: string): void {
    this.state = state;
    this.message = message;
    this.onState(state, message);
  }
}
