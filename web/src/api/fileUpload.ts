/**
 * A recorder's WAV to the server, resumably (issue 5, item 5): tus with the file's fingerprint
 * kept in localStorage, so a reload or a new drop of the same file resumes where the server
 * stopped (HEAD) instead of starting again; retries on a dropped connection, and keeps trying
 * every few seconds while the server is away.
 */
import { Upload, type DetailedError } from 'tus-js-client';
import { isRetryable, serverDetail, uploadsEndpoint } from '../capture/liveUpload';

const CHUNK_BYTES = 8 * 1024 * 1024; // per PATCH: a lost connection costs at most this much
const RETRY_DELAYS_MS = [0, 1000, 3000, 5000, 10000];
const RESUME_EVERY_MS = 5000;
const RECORDING_ID_HEADER = 'Accmocap-Recording-Id';

export type FileUploadPhase = 'uploading' | 'retrying' | 'done' | 'failed';

export interface FileUploadState {
  phase: FileUploadPhase;
  sentBytes: number;
  totalBytes: number;
  message: string;
  recordingId: string | null;
}

export class FileUpload {
  private readonly upload: Upload;
  private timer: ReturnType<typeof setTimeout> | null = null;
  private cancelled = false;
  state: FileUploadState;

  /** `extraMetadata`: more tus metadata, e.g. `{ board: <id> }` (the board it was recorded
   *  with: the recording then knows its serials and the decoder the board's profile).
   *  `endpoint`: the tus endpoint (default the workspace's; a session page gives its edit
   *  link's, sessionUploadsEndpoint). */
  constructor(
    file: File,
    private readonly onState: (state: FileUploadState) => void,
    extraMetadata: Record<string, string> = {},
    endpoint: string = uploadsEndpoint(),
  ) {
    this.state = {
      phase: 'uploading',
      sentBytes: 0,
      totalBytes: file.size,
      message: 'starting',
      recordingId: null,
    };
    this.upload = new Upload(file, {
      endpoint,
      chunkSize: CHUNK_BYTES,
      retryDelays: RETRY_DELAYS_MS,
      removeFingerprintOnSuccess: true,
      metadata: { ...extraMetadata, filename: file.name, filetype: file.type || 'audio/wav' },
      onProgress: (sent, total) =>
        this.update({
          sentBytes: sent,
          totalBytes: total,
          phase: 'uploading',
          message: 'uploading',
        }),
      onSuccess: ({ lastResponse }) => {
        const id = lastResponse.getHeader(RECORDING_ID_HEADER) ?? null;
        if (id) this.update({ phase: 'done', recordingId: id, message: 'uploaded' });
        else
          this.update({
            phase: 'failed',
            message: 'the server took the file but named no recording',
          });
      },
      onShouldRetry: (error, attempt) => {
        if (!isRetryable(error)) return false;
        this.update({
          phase: 'retrying',
          message: `connection lost; retrying (attempt ${attempt + 1}) from where the server stopped`,
        });
        return true;
      },
      onError: (error) => this.onError(error),
    });
  }

  async start(): Promise<void> {
    try {
      const previous = await this.upload.findPreviousUploads();
      const last = previous[0];
      if (last) {
        this.upload.resumeFromPreviousUpload(last);
        this.update({ message: 'resuming an earlier upload of this file' });
      }
    } catch {
      /* no storage: start afresh */
    }
    this.upload.start();
  }

  /** Still sending (or waiting to retry): leaving now would leave a partial upload behind. */
  get inFlight(): boolean {
    return !this.cancelled && (this.state.phase === 'uploading' || this.state.phase === 'retrying');
  }

  /** Stop, and delete the partial upload on the server (tus termination), so it neither waits
   *  there for a week nor becomes a recording. */
  async cancel(): Promise<void> {
    this.cancelled = true;
    if (this.timer) clearTimeout(this.timer);
    await this.upload.abort(true).catch(() => undefined);
    this.update({ phase: 'failed', message: 'cancelled' });
  }

  /** The page is going away (pagehide): stop, and send the termination as a keepalive request,
   *  which outlives the page where the library's own request would be cut off with it. */
  cancelOnUnload(): void {
    if (!this.inFlight) return;
    this.cancelled = true;
    if (this.timer) clearTimeout(this.timer);
    const url = this.upload.url;
    void this.upload.abort(false).catch(() => undefined);
    if (url)
      void fetch(url, {
        method: 'DELETE',
        keepalive: true,
        headers: { 'Tus-Resumable': '1.0.0' },
      }).catch(() => undefined);
  }

  private onError(error: Error | DetailedError): void {
    if (this.cancelled) return;
    const response = 'originalResponse' in error ? error.originalResponse : null;
    const status = response?.getStatus();
    if (!isRetryable(error)) {
      const detail = serverDetail(response?.getBody());
      this.update({
        phase: 'failed',
        message: detail ?? `the server refused the file (HTTP ${status})`,
      });
      return;
    }
    this.update({
      phase: 'retrying',
      message:
        `upload interrupted (${status ? `HTTP ${status}` : 'server unreachable'}): ` +
        'it will resume from where the server stopped',
    });
    this.timer = setTimeout(() => {
      this.timer = null;
      this.upload.start();
    }, RESUME_EVERY_MS);
  }

  private update(patch: Partial<FileUploadState>): void {
    this.state = { ...this.state, ...patch };
    this.onState(this.state);
  }
}
