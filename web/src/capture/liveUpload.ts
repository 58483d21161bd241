/**
 * Progressive upload of a live take (issue 5, item 4): the streaming WAV (wavStream.ts) goes to
 * the server's tus endpoint as it is captured, in chunks of a few seconds, with the length
 * deferred (`Upload-Defer-Length: 1`) until Stop; the last PATCH then says `Upload-Length` and
 * the server turns the file into a recording and queues its decode, like any upload.
 *
 * What can be lost: a closed tab loses what was not yet sent (at most one chunk plus the
 * worklet's half-second buffer); the rest is on the server, and `unfinishedCaptures()` lets the
 * next visit finish it. Lost Wi-Fi loses nothing while the tab stays open: the unsent audio
 * waits in the stream and the upload resumes from the server's offset (HEAD) when it answers.
 */
import { Upload, type DetailedError } from 'tus-js-client';
import { workspacePath } from '../api/workspace';
import { wavHeader, chunkBytesFor, secondsInWav } from './wavStream';

/** The current workspace's tus endpoint (its token is in the path). */
export function uploadsEndpoint(): string {
  return workspacePath('/uploads');
}

/** The tus endpoint of a session's edit link: the take lands in the session's workspace (not
 *  this browser's own), so everyone holding the session's links sees it. */
export function sessionUploadsEndpoint(editToken: string): string {
  return `/api/s/${encodeURIComponent(editToken)}/uploads`;
}
const RECORDING_ID_HEADER = 'Accmocap-Recording-Id';
const STORAGE_KEY = 'accmocap.unfinishedCaptures';
// tus-js-client's own retries, then ours: every RESUME_EVERY_MS for as long as the tab is open.
const RETRY_DELAYS_MS = [0, 1000, 3000, 5000];
const RESUME_EVERY_MS = 5000;

export type LiveUploadPhase = 'uploading' | 'retrying' | 'finishing' | 'done' | 'failed';

export interface LiveUploadState {
  phase: LiveUploadPhase;
  queuedBytes: number; // bytes handed to the upload so far (header included)
  sentBytes: number; // bytes the server has acknowledged
  message: string; // for a person: what is happening, or what went wrong
  recordingId: string | null;
}

export interface LiveUploadOptions {
  sampleRateHz: number; // the AudioContext's real rate: it goes into the WAV header
  name: string; // the recording's name on the server
  board?: string | null; // the board it is recorded with (its id): it knows its serials from it
  chunkSeconds?: number; // s of audio per PATCH (default 2)
  endpoint?: string;
  onState?: (state: LiveUploadState) => void;
}

/** A capture that started uploading and never finished (the tab closed mid-take). */
export interface UnfinishedCapture {
  url: string; // the tus upload URL
  name: string;
  startedAt: string; // ISO time
  sampleRateHz: number;
}

export class LiveUpload {
  private readonly options: Required<Omit<LiveUploadOptions, 'onState' | 'board'>> &
    Pick<LiveUploadOptions, 'onState' | 'board'>;
  private readonly controller: ReadableStreamDefaultController<Blob>;
  private readonly upload: Upload;
  private readonly startedAt = new Date().toISOString();
  private resumeTimer: ReturnType<typeof setTimeout> | null = null;
  private finished: Promise<string>;
  private resolveFinished!: (recordingId: string) => void;
  private rejectFinished!: (error: Error) => void;
  private closed = false;
  state: LiveUploadState = {
    phase: 'uploading',
    queuedBytes: 0,
    sentBytes: 0,
    message: 'uploading as it records',
    recordingId: null,
  };

  constructor(options: LiveUploadOptions) {
    this.options = { chunkSeconds: 2, endpoint: uploadsEndpoint(), ...options };
    let controller: ReadableStreamDefaultController<Blob> | null = null;
    // Blobs, not typed arrays: tus-js-client measures a chunk by its `size`.
    const stream = new ReadableStream<Blob>({ start: (c) => void (controller = c) });
    if (controller === null) throw new Error('ReadableStream did not start');
    this.controller = controller;
    this.finished = new Promise<string>((resolve, reject) => {
      this.resolveFinished = resolve;
      this.rejectFinished = reject;
    });
    this.finished.catch(() => undefined); // reported through state; finish() rethrows
    this.upload = new Upload(stream.getReader(), {
      endpoint: this.options.endpoint,
      uploadLengthDeferred: true,
      chunkSize: chunkBytesFor(this.options.sampleRateHz, this.options.chunkSeconds),
      retryDelays: RETRY_DELAYS_MS,
      storeFingerprintForResuming: false, // a stream has no fingerprint: we keep the URL ourselves
      metadata: {
        filename: `${this.options.name}.wav`,
        filetype: 'audio/wav',
        name: this.options.name,
        ...(this.options.board ? { board: this.options.board } : {}),
      },
      onUploadUrlAvailable: () => this.remember(),
      onChunkComplete: (_chunk, accepted) => {
        this.update({
          sentBytes: accepted,
          phase: this.closed ? 'finishing' : 'uploading',
          message: this.closed ? 'sending the last seconds' : 'uploading as it records',
        });
      },
      onSuccess: ({ lastResponse }) => {
        const id = lastResponse.getHeader(RECORDING_ID_HEADER) ?? null;
        forgetUnfinished(this.upload.url);
        if (id) {
          this.update({ phase: 'done', recordingId: id, message: 'uploaded' });
          this.resolveFinished(id);
        } else {
          this.fail('the server took the upload but named no recording');
        }
      },
      onShouldRetry: (error, attempt) => {
        if (!isRetryable(error)) return false;
        this.update({
          phase: 'retrying',
          message: `upload interrupted (${describeFailure(error)}); retrying (attempt ${attempt + 1}), the audio is kept here meanwhile`,
        });
        return true;
      },
      onError: (error) => this.onError(error),
    });
    this.push(wavHeader(this.options.sampleRateHz));
    this.upload.start();
  }

  /** Hand over captured PCM (interleaved 16-bit, little-endian like every browser's). */
  push(bytes: Int16Array | Uint8Array): void {
    if (this.closed) return;
    const view = new Uint8Array(bytes.buffer, bytes.byteOffset, bytes.byteLength);
    this.controller.enqueue(new Blob([view as Uint8Array<ArrayBuffer>]));
    this.update({ queuedBytes: this.state.queuedBytes + view.byteLength });
  }

  /** No more audio: send the rest with the final length; resolves to the new recording's id. */
  finish(): Promise<string> {
    if (!this.closed) {
      this.closed = true;
      this.controller.close();
      if (this.state.phase !== 'retrying') {
        this.update({ phase: 'finishing', message: 'sending the last seconds' });
      }
    }
    return this.finished;
  }

  /** Give up on this take: stop sending and forget it on the server. */
  async abort(): Promise<void> {
    this.closed = true;
    if (this.resumeTimer) clearTimeout(this.resumeTimer);
    forgetUnfinished(this.upload.url);
    await this.upload.abort(true).catch(() => undefined);
    this.fail('capture discarded');
  }

  private onError(error: Error | DetailedError): void {
    if (!isRetryable(error)) {
      const body = 'originalResponse' in error ? error.originalResponse?.getBody() : undefined;
      this.fail(`the server refused the upload: ${serverDetail(body) ?? describeFailure(error)}`);
      return;
    }
    // The network or the server is away: keep the audio and try again until it answers.
    const seconds = secondsInWav(this.state.sentBytes, this.options.sampleRateHz);
    this.update({
      phase: 'retrying',
      message:
        `upload interrupted (${describeFailure(error)}); ` +
        `${seconds.toFixed(1)} s are safe on the server, the rest is kept here and will ` +
        `resume automatically`,
    });
    this.resumeTimer = setTimeout(() => {
      this.resumeTimer = null;
      this.update({ phase: this.closed ? 'finishing' : 'uploading', message: 'resuming upload' });
      this.upload.start();
    }, RESUME_EVERY_MS);
  }

  private fail(message: string): void {
    this.update({ phase: 'failed', message });
    this.rejectFinished(new Error(message));
  }

  private remember(): void {
    const url = this.upload.url;
    if (!url) return;
    const entry: UnfinishedCapture = {
      url,
      name: this.options.name,
      startedAt: this.startedAt,
      sampleRateHz: this.options.sampleRateHz,
    };
    saveUnfinished([...unfinishedCaptures().filter((c) => c.url !== url), entry]);
  }

  private update(patch: Partial<LiveUploadState>): void {
    this.state = { ...this.state, ...patch };
    this.options.onState?.(this.state);
  }
}

function responseStatus(error: Error | DetailedError): number | undefined {
  return 'originalResponse' in error ? error.originalResponse?.getStatus() : undefined;
}

/** Worth trying again: the network or the server is away, or busy (tus's own rule). */
export function isRetryable(error: Error | DetailedError): boolean {
  const status = responseStatus(error);
  if (status === undefined || status === 0) return true;
  return !(status >= 400 && status < 500) || status === 409 || status === 423;
}

function describeFailure(error: Error | DetailedError): string {
  const status = responseStatus(error);
  return status ? `HTTP ${status}` : 'server unreachable';
}

/** The server's `{"detail": "..."}`, if the body is one. */
export function serverDetail(body: string | undefined | null): string | null {
  if (!body) return null;
  try {
    const parsed = JSON.parse(body) as { detail?: unknown };
    return typeof parsed.detail === 'string' ? parsed.detail : null;
  } catch {
    return null;
  }
}

// --- takes a closed tab left behind -----------------------------------------------------------

function storage(): Storage | null {
  try {
    return typeof localStorage === 'undefined' ? null : localStorage;
  } catch {
    return null; // storage disabled
  }
}

export function unfinishedCaptures(): UnfinishedCapture[] {
  const raw = storage()?.getItem(STORAGE_KEY);
  if (!raw) return [];
  try {
    const list = JSON.parse(raw) as unknown;
    return Array.isArray(list) ? (list as UnfinishedCapture[]).filter((c) => c && c.url) : [];
  } catch {
    return [];
  }
}

function saveUnfinished(list: UnfinishedCapture[]): void {
  storage()?.setItem(STORAGE_KEY, JSON.stringify(list));
}

export function forgetUnfinished(url: string | null): void {
  if (!url) return;
  saveUnfinished(unfinishedCaptures().filter((c) => c.url !== url));
}

/**
 * Finish a take the tab never finished: ask the server how much it has (HEAD) and declare that
 * the length (an empty PATCH with Upload-Length). The server trims a half sample frame and
 * repairs the WAV sizes. Resolves to the recording's id.
 */
export async function finishUnfinished(
  capture: UnfinishedCapture,
  fetchFn: typeof fetch = fetch,
): Promise<string> {
  const tus = { 'Tus-Resumable': '1.0.0' };
  let head: Response;
  try {
    head = await fetchFn(capture.url, { method: 'HEAD', headers: tus });
  } catch {
    throw new Error('the server is unreachable: try again when it answers');
  }
  if (head.status === 404) {
    forgetUnfinished(capture.url);
    throw new Error('the server no longer has this take (it was finished or removed)');
  }
  const done = head.headers.get(RECORDING_ID_HEADER);
  if (done) {
    forgetUnfinished(capture.url);
    return done;
  }
  const offset = head.headers.get('Upload-Offset');
  if (!head.ok || offset === null) throw new Error(`the server answered HTTP ${head.status}`);
  const patch = await fetchFn(capture.url, {
    method: 'PATCH',
    headers: {
      ...tus,
      'Upload-Offset': offset,
      'Upload-Length': offset,
      'Content-Type': 'application/offset+octet-stream',
    },
    body: new Uint8Array(0),
  });
  forgetUnfinished(capture.url);
  const id = patch.headers.get(RECORDING_ID_HEADER);
  if (!patch.ok || !id) {
    const detail = serverDetail(await patch.text().catch(() => ''));
    throw new Error(`the take could not be finished: ${detail ?? `HTTP ${patch.status}`}`);
  }
  return id;
}
