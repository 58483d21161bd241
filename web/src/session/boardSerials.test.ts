import { describe, expect, it } from 'vitest';
import { boardSerials } from './boardSerials';

function memory() {
  const m = new Map<string, string>();
  return {
    getItem: (k: string) => m.get(k) ?? null,
    setItem: (k: string, v: string) => void m.set(k, v),
  };
}

describe('the serials a browser kept before boards', () => {
  it('are read trimmed, blanks and junk dropped', () => {
    const store = memory();
    expect(boardSerials(store)).toEqual({});
    store.setItem('accmocap.board.serials', JSON.stringify({ s1: ' a1 ', s2: '', s3: 4, x: 'y' }));
    expect(boardSerials(store)).toEqual({ s1: 'a1' });
    store.setItem('accmocap.board.serials', 'not json');
    expect(boardSerials(store)).toEqual({});
  });
});
