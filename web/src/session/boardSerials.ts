/**
 * The board this browser records with (issue 12, item 1): its five sensors' serials, chosen
 * once and given to every take uploaded here, so a take knows which sensors (and so which range
 * calibrations) made it. Kept in localStorage, remembered across sessions.
 */
import type { Position } from '../api/client';

const KEY = 'accmocap.board.serials';
export const BOARD_POSITIONS: readonly Position[] = ['s1', 's2', 's3', 's4', 's5'];
export type BoardSerials = Partial<Record<Position, string>>;

type Store = Pick<Storage, 'getItem' | 'setItem'>;

function storage(): Store | null {
  try {
    return typeof localStorage === 'undefined' ? null : localStorage;
  } catch {
    return null;
  }
}

export function boardSerials(store: Store | null = storage()): BoardSerials {
  try {
    const v: unknown = JSON.parse(store?.getItem(KEY) ?? '{}');
    if (typeof v !== 'object' || v === null) return {};
    const out: BoardSerials = {};
    for (const p of BOARD_POSITIONS) {
      const s = (v as Record<string, unknown>)[p];
      if (typeof s === 'string' && s.trim()) out[p] = s.trim();
    }
    return out;
  } catch {
    return {};
  }
}

export function saveBoardSerials(serials: BoardSerials, store: Store | null = storage()): void {
  try {
    store?.setItem(KEY, JSON.stringify(serials));
  } catch {
    // storage full or disabled: the serials apply to this visit only
  }
}

/** All five serials, or null when one is missing (a take is only given a whole board). */
export function completeBoard(serials: BoardSerials): Record<Position, string> | null {
  return BOARD_POSITIONS.every((p) => serials[p])
    ? (Object.fromEntries(BOARD_POSITIONS.map((p) => [p, serials[p] as string])) as Record<
        Position,
        string
      >)
    : null;
}
