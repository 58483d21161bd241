/**
 * The five sensors' serials that browsers kept in localStorage before boards moved to the server
 * (issue 12, item 1): read once, to offer them as a new board (boards.ts legacySerials). Nothing
 * writes them any more.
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
