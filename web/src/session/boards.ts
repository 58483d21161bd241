/**
 * Boards on the page (issue 12, item 1): the board a browser records with is chosen once (its
 * id kept here; the board itself, its serials and its profile, are on the server, so every
 * session and browser of the workspace finds them again). Serials typed before boards existed
 * (localStorage `accmocap.board.serials`, boardSerials.ts) are offered once as a new board.
 */
import type { BoardPublic, Position, RecordingPublic } from '../api/client';
import { BOARD_POSITIONS, boardSerials, type BoardSerials } from './boardSerials';
import { guessRole } from './newSession';

const CURRENT_KEY = 'accmocap.board.current';
const LEGACY_KEY = 'accmocap.board.serials';

type Store = Pick<Storage, 'getItem' | 'setItem' | 'removeItem'>;

function storage(): Store | null {
  try {
    return typeof localStorage === 'undefined' ? null : localStorage;
  } catch {
    return null;
  }
}

/** The board this browser last chose on /capture or /upload (null: none). */
export function currentBoardId(store: Store | null = storage()): string | null {
  try {
    return store?.getItem(CURRENT_KEY) || null;
  } catch {
    return null;
  }
}

export function setCurrentBoardId(id: string | null, store: Store | null = storage()): void {
  try {
    if (id) store?.setItem(CURRENT_KEY, id);
    else store?.removeItem(CURRENT_KEY);
  } catch {
    // storage disabled: the choice holds for this visit only
  }
}

/** Serials this browser kept before boards existed, to offer once as a board (else null). */
export function legacySerials(store: Store | null = storage()): BoardSerials | null {
  const found = boardSerials(store);
  return Object.keys(found).length ? found : null;
}

/** The offer was taken or declined: it is not made again. */
export function forgetLegacySerials(store: Store | null = storage()): void {
  try {
    store?.removeItem(LEGACY_KEY);
  } catch {
    // nothing to forget
  }
}

/** How many of the board's five positions have a serial. */
export function serialCount(board: Pick<BoardPublic, 'sensors'>): number {
  return BOARD_POSITIONS.filter((p) => board.sensors[p]).length;
}

/** One line about a board: its serials, how many have a range calibration, its profile. */
export function boardSummary(board: BoardPublic): string {
  const n = serialCount(board);
  const ranged = board.positions.filter((p) => p.range_calibration_id !== null).length;
  const serials =
    n === 0
      ? 'no serials yet'
      : BOARD_POSITIONS.map((p) => `${p} ${board.sensors[p] ?? '—'}`).join(', ');
  const profile = board.profile ? `profile ${board.profile.name}` : 'no profile';
  return `${serials} · ${ranged} of 5 range calibrated · ${profile}`;
}

/** The serials of a form's five fields as the API takes them (blank: none). */
export function sensorsFromForm(
  fields: Partial<Record<Position, string>>,
): Record<Position, string | null> {
  return Object.fromEntries(BOARD_POSITIONS.map((p) => [p, fields[p]?.trim() || null])) as Record<
    Position,
    string | null
  >;
}

/** Whether a recording belongs to a board: made with it, or holding exactly its five serials. */
export function madeWith(rec: Pick<RecordingPublic, 'board_id' | 'sensors'>, board: BoardPublic) {
  if (rec.board_id === board.id) return true;
  return (
    serialCount(board) === BOARD_POSITIONS.length &&
    BOARD_POSITIONS.every((p) => rec.sensors?.[p] === board.sensors[p])
  );
}

/**
 * The recordings range calibration may use for a board: every decoded recording made with it
 * (or holding its serials), the session's own range sweeps first, then the others newest first.
 */
export function boardSweeps(
  recordings: readonly RecordingPublic[],
  board: BoardPublic,
  sessionSweeps: ReadonlySet<string> = new Set(),
): RecordingPublic[] {
  const mine = recordings.filter((r) => r.status === 'done' && madeWith(r, board));
  const rank = (r: RecordingPublic) => (sessionSweeps.has(r.id) ? 0 : 1);
  return [...mine].sort(
    (a, b) =>
      rank(a) - rank(b) || (a.created_at < b.created_at ? 1 : a.created_at > b.created_at ? -1 : 0),
  );
}

/** A take the range step may compute from. */
export interface SweepChoice {
  id: string;
  name: string;
}

/**
 * The range step's choices in two groups (issue 12's "noticed and left"): the sweeps — the
 * session's range-sweep takes and recordings whose name says sweep or range (what /upload
 * guesses, and what a newcomer following the README calls them) — and every other take, which
 * may still be chosen. The browser cannot see a recording's role in other sessions, so the name
 * stands in for it there. Order is kept within each group.
 */
export function groupSweeps(
  choices: readonly SweepChoice[],
  sessionSweeps: ReadonlySet<string>,
): { sweeps: SweepChoice[]; others: SweepChoice[] } {
  const isSweep = (c: SweepChoice) =>
    sessionSweeps.has(c.id) || guessRole(c.name) === 'range_sweep';
  return { sweeps: choices.filter(isSweep), others: choices.filter((c) => !isSweep(c)) };
}
