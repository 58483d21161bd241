/**
 * A WAV uploaded into a session through its edit link (tus, through the link's uploads
 * endpoint), as the Takes panel and the wizard's sweep upload do: the file is checked first (a
 * file that is not a stereo WAV is refused before any byte goes), and an upload still in flight
 * when the page goes or the component unmounts is cancelled and its partial bytes deleted on the
 * server (tus termination), so it never turns into a take nobody added.
 */
import { useEffect, useRef, useState } from 'react';
import { FileUpload, type FileUploadState } from '../api/fileUpload';
import { checkRecordingFile, formatBytes } from '../capture/fileCheck';
import { sessionUploadsEndpoint } from '../capture/liveUpload';
import { StatusLine } from './kit/kit';

export interface SessionUpload {
  upload: FileUploadState | null;
  /** Why the last file was refused before it went (one sentence), or null. */
  refused: string | null;
  busy: boolean;
  send: (file: File, meta: Record<string, string>) => Promise<void>;
}

/** `onDone(recordingId, fileName)` once the server has the whole file. */
export function useSessionUpload(
  token: string,
  onDone: (recordingId: string, fileName: string) => void,
): SessionUpload {
  const [upload, setUpload] = useState<FileUploadState | null>(null);
  const [refused, setRefused] = useState<string | null>(null);
  const job = useRef<FileUpload | null>(null);
  const onDoneRef = useRef(onDone);
  onDoneRef.current = onDone;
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

  const send = async (file: File, meta: Record<string, string>) => {
    const verdict = await checkRecordingFile(file);
    setRefused(verdict.ok ? null : verdict.message);
    if (!verdict.ok) {
      setUpload(null);
      return;
    }
    const made = new FileUpload(
      file,
      (state) => {
        if (job.current !== made) return; // cancelled: the component is gone
        setUpload({ ...state });
        if (state.phase === 'done' && state.recordingId)
          onDoneRef.current(state.recordingId, file.name);
      },
      meta,
      sessionUploadsEndpoint(token),
    );
    job.current = made;
    void made.start();
  };

  const busy = upload?.phase === 'uploading' || upload?.phase === 'retrying';
  return { upload, refused, busy, send };
}

/** The refusal and the upload's progress, one status line each; `doneText` once it is in. */
export function SessionUploadStatus({ state, doneText }: { state: SessionUpload; doneText: string }) {
  const { upload, refused } = state;
  return (
    <>
      {refused && <StatusLine tone="problem">{refused}</StatusLine>}
      {upload && (
        <StatusLine
          tone={upload.phase === 'failed' ? 'problem' : upload.phase === 'done' ? 'ok' : 'busy'}
        >
          {upload.phase === 'done'
            ? doneText
            : upload.phase === 'failed'
              ? `Upload failed: ${upload.message}`
              : `${upload.message}: ${formatBytes(upload.sentBytes)} of ${formatBytes(upload.totalBytes)}`}
        </StatusLine>
      )}
    </>
  );
}
