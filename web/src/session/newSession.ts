/**
 * A new session from recordings (issue 12, items 2 and 7): the takes in their roles, the
 * skeleton template, the board (and its serials, so the wizard does not ask for them again), the
 * take to play (the last motion take). Pure: the pages that make sessions (/upload, /sessions)
 * share it.
 */
import {
  emptyDocument,
  POSITIONS,
  templateRig,
  withTake,
  type SessionDoc,
  type TakeRole,
} from './document';
import type { BoardSerials } from './boardSerials';

export interface NewTake {
  recordingId: string;
  role: TakeRole;
}

export function sessionFromTakes(
  name: string,
  template: string,
  takes: readonly NewTake[],
  serials: BoardSerials = {},
  board: string | null = null,
): SessionDoc {
  let doc: SessionDoc = { ...emptyDocument(name), rig: templateRig(template) };
  for (const t of takes) doc = withTake(doc, t.recordingId, t.role);
  const motion = takes.filter((t) => t.role === 'motion').at(-1);
  doc.active_take = motion?.recordingId ?? null;
  doc.sensor_serials = Object.fromEntries(
    POSITIONS.map((p) => [p, serials[p]?.trim() || null]),
  ) as SessionDoc['sensor_serials'];
  doc.board = board; // takes added later inherit it; the wizard reads its serials
  return doc;
}

/**
 * The role a file's name suggests (a newcomer names them after the README: sweep.wav,
 * legs-cal.wav, walk.wav): a sweep, a calibration, else motion. Only a first guess: the page
 * shows it in a select to change.
 */
export function guessRole(fileName: string): TakeRole {
  const n = fileName.toLowerCase();
  if (/sweep|range/.test(n)) return 'range_sweep';
  if (/(^|[^a-z])cal|calib|mount/.test(n)) return 'mounting_calibration';
  return 'motion';
}
