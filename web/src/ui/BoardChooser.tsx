/**
 * The board chooser (issue 12, item 1): a combobox named "Board" on /capture, /upload and the
 * session page. Its last option, "New board…", opens a form (a name and the five sensors'
 * serials, "Save board"); "Edit board" changes the chosen one. Boards live on the server, so
 * what one learnt (serials, range calibrations) is found again in every session and browser of
 * the workspace. Serials this browser typed before boards existed are offered once as a board.
 * On a session page (`editToken`: the link it was opened with) boards are made and changed in
 * the session's workspace through that link, which need not be this browser's own workspace.
 */
import { useEffect, useState } from 'react';
import {
  createBoard,
  listBoards,
  updateBoard,
  type BoardPublic,
  type Position,
} from '../api/client';
import { BOARD_POSITIONS } from '../session/boardSerials';
import {
  boardSummary,
  forgetLegacySerials,
  legacySerials,
  sensorsFromForm,
} from '../session/boards';
import { Button, Input, Select, StatusLine } from './kit/kit';
import './board.css';

export const NEW_BOARD = '__new__';

interface Props {
  /** The chosen board's id (null: none). */
  value: string | null;
  onChange: (id: string | null, board: BoardPublic | null) => void;
  disabled?: boolean;
  /** Told with the boards whenever they are (re)loaded. */
  onBoards?: (boards: BoardPublic[]) => void;
  hint?: string;
  /** Changed by the page when the board learnt something (a range computed): read it again. */
  refresh?: number;
  /** A session's edit link: boards are saved in the session's workspace through it. */
  editToken?: string | null;
}

type Form = { mode: 'new' | 'edit'; name: string; serials: Partial<Record<Position, string>> };

export function BoardChooser({
  value,
  onChange,
  disabled,
  onBoards,
  hint,
  refresh = 0,
  editToken = null,
}: Props) {
  const [boards, setBoards] = useState<BoardPublic[] | null>(null);
  const [form, setForm] = useState<Form | null>(null);
  const [error, setError] = useState<string | null>(null);
  const [saving, setSaving] = useState(false);
  const [legacy, setLegacy] = useState(() => legacySerials());

  const reload = async (): Promise<BoardPublic[]> => {
    const list = await listBoards();
    setBoards(list);
    onBoards?.(list);
    return list;
  };
  useEffect(() => {
    reload().catch((e: unknown) =>
      setError(`The boards did not load: ${e instanceof Error ? e.message : String(e)}`),
    );
  }, [refresh]);

  const chosen = boards?.find((b) => b.id === value) ?? null;
  const options = [
    { value: '', label: boards === null ? 'loading boards…' : 'No board' },
    ...(boards ?? []).map((b) => ({ value: b.id, label: b.name })),
    { value: NEW_BOARD, label: 'New board…' },
  ];

  const openNew = (serials: Partial<Record<Position, string>> = {}) =>
    setForm({ mode: 'new', name: `Board ${(boards?.length ?? 0) + 1}`, serials });

  const save = async () => {
    if (!form) return;
    setSaving(true);
    setError(null);
    try {
      const body = { name: form.name.trim(), sensors: sensorsFromForm(form.serials) };
      const saved =
        form.mode === 'edit' && chosen
          ? await updateBoard(chosen.id, body, editToken)
          : await createBoard(body, editToken);
      await reload();
      setForm(null);
      onChange(saved.id, saved);
    } catch (e) {
      setError(`The board was not saved: ${e instanceof Error ? e.message : String(e)}`);
    } finally {
      setSaving(false);
    }
  };

  const takeLegacy = () => {
    if (!legacy) return;
    forgetLegacySerials();
    setLegacy(null);
    openNew(legacy);
  };

  return (
    <div className="board-chooser" data-testid="board-chooser">
      <div className="board-chooser__row">
        <Select
          label="Board"
          options={options}
          value={form?.mode === 'new' ? NEW_BOARD : (value ?? '')}
          disabled={disabled || boards === null}
          hint={hint}
          onChange={(e) => {
            const v = e.target.value;
            if (v === NEW_BOARD) {
              openNew();
              return;
            }
            setForm(null);
            onChange(v || null, boards?.find((b) => b.id === v) ?? null);
          }}
        />
        {chosen && !form && (
          <Button
            disabled={disabled}
            onClick={() =>
              setForm({
                mode: 'edit',
                name: chosen.name,
                serials: Object.fromEntries(
                  BOARD_POSITIONS.map((p) => [p, chosen.sensors[p] ?? '']),
                ),
              })
            }
          >
            Edit board
          </Button>
        )}
      </div>
      {chosen && !form && (
        <p className="muted small" data-testid="board-summary">
          {boardSummary(chosen)}
        </p>
      )}
      {legacy && !form && (
        <p className="small" data-testid="board-legacy">
          This browser kept serials from before boards (
          {BOARD_POSITIONS.map((p) => legacy[p] ?? '—').join(', ')}).{' '}
          <Button onClick={takeLegacy}>Make them a board</Button>{' '}
          <Button
            variant="quiet"
            onClick={() => {
              forgetLegacySerials();
              setLegacy(null);
            }}
          >
            Not now
          </Button>
        </p>
      )}
      {form && (
        <form
          className="board-chooser__form"
          aria-label={form.mode === 'new' ? 'New board' : 'Edit board'}
          onSubmit={(e) => {
            e.preventDefault();
            void save();
          }}
        >
          <Input
            label="Board name"
            value={form.name}
            maxLength={80}
            required
            onChange={(e) => setForm({ ...form, name: e.target.value })}
          />
          {BOARD_POSITIONS.map((p) => (
            <Input
              key={p}
              label={`Serial of ${p}`}
              value={form.serials[p] ?? ''}
              maxLength={64}
              size={8}
              onChange={(e) =>
                setForm({ ...form, serials: { ...form.serials, [p]: e.target.value } })
              }
            />
          ))}
          <div className="board-chooser__actions">
            <Button type="submit" variant="primary" disabled={saving || !form.name.trim()}>
              {saving ? 'Saving…' : 'Save board'}
            </Button>
            <Button onClick={() => setForm(null)}>Cancel</Button>
          </div>
        </form>
      )}
      {error && (
        <StatusLine tone="problem" data-error-for="board">
          {error}
        </StatusLine>
      )}
    </div>
  );
}
