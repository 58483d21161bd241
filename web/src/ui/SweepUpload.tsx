/**
 * The wizard's way to bring a sweep in when it is opened through an edit link alone: an edit
 * link reaches the session's takes, not the workspace's other recordings (its board's sweeps in
 * other sessions), so the wizard says so in one sentence and uploads a sweep into this session
 * (through the link, with the session's board), one tap away. The uploaded take joins the
 * session as its range sweep.
 */
import { FileInput } from './kit/kit';
import { SessionUploadStatus, useSessionUpload } from './sessionUpload';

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
  const state = useSessionUpload(token, onUploaded);
  return (
    <div className="transport" data-testid="sweep-by-link">
      <span className="small">{sweepByLinkText(elsewhere)}</span>
      <FileInput
        label="Upload a sweep"
        accept=".wav,audio/wav,audio/x-wav"
        aria-label="Upload a sweep (into this session)"
        disabled={state.busy}
        onChange={(e) => {
          const file = e.target.files?.[0];
          if (file) void state.send(file, board ? { board } : {});
          e.target.value = '';
        }}
      />
      <SessionUploadStatus
        state={state}
        doneText="Uploaded into this session as its sweep; it decodes now."
      />
    </div>
  );
}
