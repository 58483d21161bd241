/**
 * The wizard's way to bring a sweep in when it is opened through an edit link alone: an edit
 * link reaches the session's takes, not the workspace's other recordings (its board's sweeps in
 * other sessions), so the wizard says so in one sentence and uploads a sweep into this session
 * (through the link, with the session's board), one tap away. The uploaded take joins the
 * session as its range sweep.
 */
import { useEffect, useRef, useState } from 'react';
import { FileUpload, type FileUploadState } from '../api/fileUpload';
import { checkRecordingFile, formatBytes } from '../capture/fileCheck';
import { sessionUploadsEndpoint } from '../capture/liveUpload';
import { FileInput, StatusLine } from './kit/kit';

export function sweepByLinkText(elsewhere: number): string {
  const theirs =
    elsewhere === 0
      ? ''
      : elsewhere === 1
        ? ' (not the board’s sweep in another session)'
        : ` (not the board’s ${elsewhere} sweeps in other sessions)`;
  return `This edit link reaches this session’s takes only${theirs}: upload a sweep into this session to compute from it.`;
}

export function SweepUpload({
  token,
  board,
  elsewhere,
  onUploaded,
}: {
  token: string; // the session's edit link
  board: string | null; // the session's board, given to the upload
  /** How many of the board's sweeps are in the workspace outside this session. */
  elsewhere: number;
  onUploaded: (recordingId: string, name: string) => void;
}) {
  const [upload, setUpload] = useState<FileUploadState | null>(null);
  const [refused, setRefused] = useState<string | null>(null);
  const job = useRef<FileUpload | null>(null);
  const onUploadedRef = useRef(onUploaded);
  onUploadedRef.current = onUploaded;
  // one still in flight when the page goes is cancelled (tus termination), as the Takes panel's
  useEffect(() => {
    const onPageHide = () => job.current?.cancelOnUnload();
    window.addEventListener('pagehide', onPageHide);
    return () => {
      window.removeEventListener('pagehide', onPageHide);
      const j = job.current;
      job.current = null;
      if (j?.inFlight) void j.cancel();
    };
  }, []);

  const send = async (file: File) => {
    const verdict = await checkRecordingFile(file);
    setRefused(verdict.ok ? null : verdict.message);
    if (!verdict.ok) {
      setUpload(null);
      return;
    }
    const made = new FileUpload(
      file,
      (state) => {
        if (job.current !== made) return;
        setUpload({ ...state });
        if (state.phase === 'done' && state.recordingId)
          onUploadedRef.current(state.recordingId, file.name);
      },
      board ? { board } : {},
      sessionUploadsEndpoint(token),
    );
    job.current = made;
    void made.start();
  };

  const busy = upload?.phase === 'uploading' || upload?.phase === 'retrying';
  return (
    <div className="transport" data-testid="sweep-by-link">
      <span className="small">{sweepByLinkText(elsewhere)}</span>
      <FileInput
        label="Upload a sweep"
        accept=".wav,audio/wav,audio/x-wav"
        aria-label="Upload a sweep (into this session)"
        disabled={busy}
        onChange={(e) => {
          const file = e.target.files?.[0];
          if (file) void send(file);
          e.target.value = '';
        }}
      />
      {refused && <StatusLine tone="problem">{refused}</StatusLine>}
      {upload && (
        <StatusLine
          tone={upload.phase === 'failed' ? 'problem' : upload.phase === 'done' ? 'ok' : 'busy'}
        >
          {upload.phase === 'done'
            ? 'Uploaded into this session as its sweep; it decodes now.'
            : upload.phase === 'failed'
              ? `Upload failed: ${upload.message}`
              : `${upload.message}: ${formatBytes(upload.sentBytes)} of ${formatBytes(upload.totalBytes)}`}
        </StatusLine>
      )}
    </div>
  );
}
