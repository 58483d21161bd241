import { describe, expect, it } from 'vitest';
import { boardSerials, completeBoard, saveBoardSerials } from './boardSerials';

function memory() {
  const m = new Map<string, string>();
  return {
    getItem: (k: string) => m.get(k) ?? null,
    setItem: (k: string, v: string) => void m.set(k, v),
  };
}

describe('the board’s serials', () => {
  it('are remembered, trimmed, and given to a take only when all five are set', () => {
    const store = memory();
    saveBoardSerials({ s1: ' a1 ', s2: 'a2', s3: 'a3', s4: 'a4' }, store);
    expect(boardSerials(store).s1).toBe('a1');
    expect(completeBoard(boardSerials(store))).toBeNull();
    saveBoardSerials({ ...boardSerials(store), s5: 'a5' }, store);
    expect(completeBoard(boardSerials(store))).toEqual({
      s1: 'a1',
      s2: 'a2',
      s3: 'a3',
      s4: 'a4',
      s5: 'a5',
    });
  });
});
