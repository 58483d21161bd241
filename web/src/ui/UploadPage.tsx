/**
 * /upload (issue 5, item 5): drop any number of recorder WAVs; each is checked locally, sent
 * resumably (api/fileUpload.ts), then decoded on the server, with a bar for each step.
 */
import { useCallback, useEffect, useRef, useState, type DragEvent } from 'react';
import { Link } from 'react-router-dom';
import { FileUpload, type FileUploadState } from '../api/fileUpload';
import { describeProgress, watchRecording, type Unwatch } from '../api/recordingEvents';
import type { BoardPublic, JobEvent } from '../api/client';
import { checkRecordingFile, formatBytes } from '../capture/fileCheck';
import type { TakeRole } from '../session/document';
import { guessRole } from '../session/newSession';
import { TAKE_ROLES } from '../session/takes';
import { NewSessionFromUploads } from './NewSessionFromUploads';
import { currentBoardId, setCurrentBoardId } from '../session/boards';
import { BoardChooser } from './BoardChooser';
import { Button, FileInput } from './kit/kit';
import { ProgressBar } from './ProgressBar';
import './pages.css';

interface Row {
  key: number;
  name: string;
  bytes: number;
  summary: string; // from the local header check
  refused: string | null; // the local check's reason, when the file is not sent
  upload: FileUploadState | null;
  decode: JobEvent | null;
  board?: string; // the board the take was uploaded with
  role: TakeRole; // its role in the session made from these uploads
}

export function UploadPage() {
  const [rows, setRows] = useState<Row[]>([]);
  const [dragging, setDragging] = useState(false);
  const nextKey = useRef(1);
  const uploads = useRef(new Map<number, FileUpload>());
  const watchers = useRef(new Map<number, Unwatch>());

  const patch = useCallback((key: number, change: Partial<Row>) => {
    setRows((rs) => rs.map((r) => (r.key === key ? { ...r, ...change } : r)));
  }, []);

  useEffect(
    () => () => {
      watchers.current.forEach((stop) => stop());
    },
    [],
  );

  // the board every take dropped here is recorded with: chosen once, kept in this browser
  const [boardId, setBoardId] = useState<string | null>(() => currentBoardId());
  const [board, setBoard] = useState<BoardPublic | null>(null);
  const chooseBoard = (id: string | null, b: BoardPublic | null) => {
    setBoardId(id);
    setBoard(b);
    setCurrentBoardId(id);
  };

  const addFiles = async (files: FileList | File[]) => {
    for (const file of Array.from(files)) {
      const key = nextKey.current++;
      const row: Row = {
        key,
        name: file.name,
        bytes: file.size,
        summary: 'checking…',
        refused: null,
        upload: null,
        decode: null,
        role: guessRole(file.name),
      };
      setRows((rs) => [...rs, row]);
      const verdict = await checkRecordingFile(file);
      if (!verdict.ok) {
        patch(key, { summary: '', refused: verdict.message });
        continue;
      }
      patch(key, { summary: verdict.message, board: board?.name });
      // the take knows its sensors from the board it is uploaded with (the server's board)
      const meta: Record<string, string> = boardId ? { board: boardId } : {};
      const upload = new FileUpload(
        file,
        (state) => {
          patch(key, { upload: state });
          if (state.phase === 'done' && state.recordingId && !watchers.current.has(key)) {
            watchers.current.set(
              key,
              watchRecording(state.recordingId, (event) => patch(key, { decode: event })),
            );
          }
        },
        meta,
      );
      uploads.current.set(key, upload);
      void upload.start();
    }
  };

  const onDrop = (event: DragEvent) => {
    event.preventDefault();
    setDragging(false);
    if (event.dataTransfer.files.length) void addFiles(event.dataTransfer.files);
  };

  return (
    <section className="page upload">
      <h1>Upload recordings</h1>
      <p className="page__lede">
        WAV files from an MP3 player or any recorder, as many as you like. Uploads resume after a
        lost connection or a reload (drop the same file again).
      </p>
      <BoardChooser
        value={boardId}
        onChange={chooseBoard}
        onBoards={(list) => {
          const found = list.find((b) => b.id === boardId) ?? null;
          setBoard(found);
          if (!found && boardId) chooseBoard(null, null); // deleted since
        }}
        hint="Every take you upload is given this board: it knows its sensors' serials (and so their range calibrations) from it."
      />
      <div
        className={`dropzone${dragging ? ' dropzone--over' : ''}`}
        onDragOver={(e) => {
          e.preventDefault();
          setDragging(true);
        }}
        onDragLeave={() => setDragging(false)}
        onDrop={onDrop}
        data-testid="dropzone"
      >
        <p>Drop WAV files here, or</p>
        <FileInput
          label="Choose files…"
          variant="primary"
          accept=".wav,audio/wav,audio/x-wav,audio/*"
          multiple
          aria-label="Choose files… (WAV recordings to upload)"
          onChange={(e) => {
            if (e.target.files?.length) void addFiles(e.target.files);
            e.target.value = '';
          }}
        />
      </div>

      {rows.length > 0 ? (
        <ul className="upload__list">
          {rows.map((row) => (
            <UploadRow
              key={row.key}
              row={row}
              onCancel={() => void uploads.current.get(row.key)?.cancel()}
              onRole={(role) => patch(row.key, { role })}
            />
          ))}
        </ul>
      ) : null}
      {rows.some((r) => r.upload?.recordingId) ? (
        <NewSessionFromUploads
          takes={rows.flatMap((r) =>
            r.upload?.recordingId && r.decode?.status !== 'failed'
              ? [{ recordingId: r.upload.recordingId, role: r.role }]
              : [],
          )}
          board={board}
        />
      ) : null}
    </section>
  );
}

function UploadRow({
  row,
  onCancel,
  onRole,
}: {
  row: Row;
  onCancel: () => void;
  onRole: (role: TakeRole) => void;
}) {
  const up = row.upload;
  const uploadText = row.refused
    ? row.refused
    : !up
      ? row.summary
      : up.phase === 'done'
        ? 'uploaded'
        : up.phase === 'failed'
          ? up.message
          : `${up.message} · ${formatBytes(up.sentBytes)} of ${formatBytes(up.totalBytes)}`;
  const failed = Boolean(row.refused) || up?.phase === 'failed';
  return (
    <li
      className={`upload__item${failed ? ' upload__item--failed' : ''}`}
      data-testid="upload-item"
    >
      <div className="upload__head">
        <strong>{row.name}</strong> <span className="muted">{formatBytes(row.bytes)}</span>
        {row.summary && !row.refused ? <span className="muted"> · {row.summary}</span> : null}
        {!failed ? (
          <label className="upload__role">
            use as{' '}
            <select
              className="kit-input kit-select"
              aria-label={`role of ${row.name}`}
              value={row.role}
              onChange={(e) => onRole(e.target.value as TakeRole)}
            >
              {TAKE_ROLES.map((r) => (
                <option key={r.role} value={r.role}>
                  {r.label}
                </option>
              ))}
            </select>
          </label>
        ) : null}
        {up && (up.phase === 'uploading' || up.phase === 'retrying') ? (
          <Button variant="quiet" onClick={onCancel}>
            Cancel
          </Button>
        ) : null}
      </div>
      <div className="upload__step">
        <span className="upload__step-label">upload</span>
        <ProgressBar
          label={`upload of ${row.name}`}
          value={row.refused ? 0 : up ? up.sentBytes / Math.max(1, up.totalBytes) : 0}
          tone={failed ? 'problem' : up?.phase === 'done' ? 'ok' : 'normal'}
        />
        <span
          className="upload__step-text"
          role={failed ? 'alert' : undefined}
          data-testid="upload-text"
        >
          {uploadText}
        </span>
      </div>
      {row.board ? (
        <div className="upload__step">
          <span className="upload__step-wide muted small" data-testid="upload-board">
            board: {row.board}
          </span>
        </div>
      ) : null}
      {up?.recordingId ? (
        <div className="upload__step">
          <span className="upload__step-label">decode</span>
          <ProgressBar
            label={`decoding of ${row.name}`}
            value={row.decode?.status === 'done' ? 1 : (row.decode?.progress ?? 0)}
            tone={
              row.decode?.status === 'failed'
                ? 'problem'
                : row.decode?.status === 'done'
                  ? 'ok'
                  : 'normal'
            }
          />
          <span className="upload__step-text" data-testid="decode-text">
            {row.decode ? describeProgress(row.decode) : 'queued for decoding'}
            {row.decode?.status === 'done' ? (
              <>
                {' · '}
                <Link to="/recordings">recordings</Link>
              </>
            ) : null}
          </span>
        </div>
      ) : null}
    </li>
  );
}
