/**
 * The session's takes (issue 12, item 2): each with its role, renamed, reordered, removed,
 * played; more added here: a WAV uploaded from this panel (with the session's board, so it knows
 * its sensors), or one of the workspace's recordings. Edits go to the document; a rename goes to
 * the recording itself (its name is the workspace's, seen in every session that holds it).
 * Uploads, the list, a rename and each take's board go through the session's edit link
 * (`token`): the session's workspace, which need not be this browser's own (someone given only
 * the edit link).
 */
import { useEffect, useRef, useState } from 'react';
import { Link } from 'react-router-dom';
import {
  apiErrorText,
  renameSessionTake,
  sessionWorkspaceRecordings,
  setRecordingBoard,
  type BoardPublic,
  type RecordingPublic,
} from '../api/client';
import { withTake, type SessionDoc, type TakeRole } from '../session/document';
import { TAKE_ROLES, movedTake, withTakeRole, withoutTake } from '../session/takes';
import { Button, FileInput, Input, Select, StatusLine } from './kit/kit';
import { SessionUploadStatus, useSessionUpload } from './sessionUpload';

const ROLE_OPTIONS = TAKE_ROLES.map((r) => ({ value: r.role, label: r.label }));

export function TakesPanel({
  token,
  doc,
  names,
  playing,
  boards = [],
  listed = 0,
  onChange,
  onPlay,
  onBoardSet,
}: {
  token: string; // the session's edit link
  doc: SessionDoc;
  names: Readonly<Record<string, string>>;
  playing: string | null;
  /** The session's workspace's boards (the page's board chooser read them). */
  boards?: readonly BoardPublic[];
  /** Bumped by the page when the server may have changed the takes (the session's board
   *  saved gives it to the takes without one): the list is read again. */
  listed?: number;
  onChange: (doc: SessionDoc) => void;
  onPlay: (recordingId: string) => void;
  /** A take was given another board (its serials changed: the page opens it again). */
  onBoardSet?: (recordingId: string) => void;
}) {
  const [recordings, setRecordings] = useState<RecordingPublic[]>([]);
  const [adding, setAdding] = useState('');
  const [role, setRole] = useState<TakeRole>('motion');
  const [renamed, setRenamed] = useState<Record<string, string>>({});
  const [renaming, setRenaming] = useState<{ id: string; name: string } | null>(null);
  const [renameError, setRenameError] = useState<string | null>(null);
  const [boardError, setBoardError] = useState<{ id: string; text: string } | null>(null);
  const docRef = useRef(doc);
  docRef.current = doc;
  const refresh = () =>
    sessionWorkspaceRecordings(token).then(setRecordings, () => setRecordings([]));
  useEffect(() => {
    void refresh();
  }, [token, listed]);

  const inSession = new Set(doc.takes.map((t) => t.recording_id));
  const addable = recordings.filter((r) => !inSession.has(r.id));
  const nameOf = (id: string) =>
    renamed[id] ?? names[id] ?? recordings.find((r) => r.id === id)?.name ?? 'a recording';

  const saveName = async () => {
    if (!renaming) return;
    const name = renaming.name.trim();
    if (!name) {
      setRenameError('A take needs a name: type one, or Cancel.');
      return;
    }
    try {
      await renameSessionTake(token, renaming.id, name);
      setRenamed((r) => ({ ...r, [renaming.id]: name }));
      setRenaming(null);
      setRenameError(null);
    } catch (e) {
      setRenameError(`Not renamed: ${apiErrorText(e)}`);
    }
  };

  /** The board a take was recorded with, set in the session's workspace (edit link). */
  const chooseBoard = async (id: string, boardId: string | null) => {
    setBoardError(null);
    try {
      const rec = await setRecordingBoard(id, boardId, token);
      setRecordings((list) => list.map((r) => (r.id === id ? rec : r)));
      onBoardSet?.(id);
    } catch (e) {
      setBoardError({ id, text: `The board was not set: ${apiErrorText(e)}` });
    }
  };
  const boardOptions = [
    { value: '', label: 'no board' },
    ...boards.map((b) => ({ value: b.id, label: b.name })),
  ];

  // added with the role chosen when the file was picked
  const pickedRole = useRef(role);
  const uploading = useSessionUpload(token, (recordingId, fileName) => {
    setRenamed((r) => ({ ...r, [recordingId]: fileName }));
    onChange(withTake(docRef.current, recordingId, pickedRole.current));
    void refresh();
  });
  const uploadHere = (file: File) => {
    pickedRole.current = role;
    return uploading.send(file, doc.board ? { board: doc.board } : {});
  };

  return (
    <div className="panel" data-testid="takes">
      <h3>Takes</h3>
      {doc.takes.length === 0 && (
        <p className="muted">No takes yet: upload a WAV or add a recording below.</p>
      )}
      {doc.takes.map((t, i) => {
        const name = nameOf(t.recording_id);
        const editing = renaming?.id === t.recording_id;
        // its board, where it is one of the session's workspace's recordings (not the demo's)
        const rec = recordings.find((r) => r.id === t.recording_id);
        return (
          <div className="take-row" key={t.recording_id} data-take={name}>
            {editing ? (
              <form
                className="take-row__rename"
                onSubmit={(e) => {
                  e.preventDefault();
                  void saveName();
                }}
              >
                <Input
                  label={`new name of ${name}`}
                  hideLabel
                  value={renaming.name}
                  autoFocus
                  onChange={(e) => setRenaming({ id: t.recording_id, name: e.target.value })}
                />
                <Button type="submit" variant="primary">
                  Save name
                </Button>
                <Button
                  variant="quiet"
                  onClick={() => {
                    setRenaming(null);
                    setRenameError(null);
                  }}
                >
                  Cancel
                </Button>
              </form>
            ) : (
              <span className="take-row__name">
                {name}
                {playing === t.recording_id ? ' (playing)' : ''}
              </span>
            )}
            {editing && renameError && (
              <StatusLine tone="problem" className="take-row__error">
                {renameError}
              </StatusLine>
            )}
            <Select
              label={`role of ${name}`}
              hideLabel
              options={ROLE_OPTIONS}
              value={t.role}
              onChange={(e) =>
                onChange(withTakeRole(doc, t.recording_id, e.target.value as TakeRole))
              }
            />
            {rec && (
              <Select
                label={`board of ${name}`}
                hideLabel
                options={
                  rec.board_id && !boards.some((b) => b.id === rec.board_id)
                    ? [...boardOptions, { value: rec.board_id, label: 'a board not listed' }]
                    : boardOptions
                }
                value={rec.board_id ?? ''}
                onChange={(e) => void chooseBoard(t.recording_id, e.target.value || null)}
              />
            )}
            {boardError?.id === t.recording_id && (
              <StatusLine tone="problem" className="take-row__error">
                {boardError.text}
              </StatusLine>
            )}
            <div className="take-row__actions">
              <Button
                variant="quiet"
                aria-label={`move ${name} up`}
                disabled={i === 0}
                onClick={() => onChange(movedTake(doc, t.recording_id, -1))}
              >
                ↑
              </Button>
              <Button
                variant="quiet"
                aria-label={`move ${name} down`}
                disabled={i === doc.takes.length - 1}
                onClick={() => onChange(movedTake(doc, t.recording_id, 1))}
              >
                ↓
              </Button>
              {!editing && (
                <Button
                  variant="quiet"
                  aria-label={`rename ${name}`}
                  onClick={() => {
                    setRenaming({ id: t.recording_id, name });
                    setRenameError(null);
                  }}
                >
                  Rename
                </Button>
              )}
              {playing !== t.recording_id && (
                <Button onClick={() => onPlay(t.recording_id)}>Switch to this take</Button>
              )}
              <Button
                variant="danger"
                aria-label={`remove ${name} from the session`}
                onClick={() => onChange(withoutTake(doc, t.recording_id))}
              >
                Remove
              </Button>
            </div>
          </div>
        );
      })}
      <div className="take-add">
        <Select
          label="role of the added take"
          options={TAKE_ROLES.map((r) => ({ value: r.role, label: `as ${r.label}` }))}
          value={role}
          onChange={(e) => setRole(e.target.value as TakeRole)}
        />
        <div className="take-add__row">
          <FileInput
            label="Upload a WAV here"
            variant="primary"
            accept=".wav,audio/wav,audio/x-wav"
            aria-label="Upload a WAV here (into this session)"
            disabled={uploading.busy}
            onChange={(e) => {
              const file = e.target.files?.[0];
              if (file) void uploadHere(file);
              e.target.value = '';
            }}
          />
        </div>
        <SessionUploadStatus
          state={uploading}
          doneText="Uploaded and added to this session; it decodes now and plays when it is done."
        />
        <div className="take-add__row">
          <Select
            label="recording to add"
            hideLabel
            options={[
              { value: '', label: 'add a recording…' },
              ...addable.map((r) => ({
                value: r.id,
                label: `${r.name || 'Untitled recording'} (${Math.round(r.duration_s)} s)`,
              })),
            ]}
            value={adding}
            onChange={(e) => setAdding(e.target.value)}
          />
          <Button
            disabled={!adding}
            onClick={() => {
              onChange(withTake(doc, adding, role));
              setAdding('');
            }}
          >
            Add
          </Button>
        </div>
      </div>
      <p className="muted small">
        Or <Link to="/capture">capture one</Link> from the line-in; a live take recorded on this
        page is added here by itself.{' '}
        {doc.board ? 'Uploads here are given the session’s board.' : ''}
      </p>
    </div>
  );
}
