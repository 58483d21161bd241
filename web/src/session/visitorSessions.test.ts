import { describe, expect, it } from 'vitest';
import { forgetSession, rememberSession, visitorDemo, visitorSessions } from './visitorSessions';

function memory() {
  const m = new Map<string, string>();
  return {
    getItem: (k: string) => m.get(k) ?? null,
    setItem: (k: string, v: string) => void m.set(k, v),
  };
}

describe('the visitor’s sessions', () => {
  it('keeps the newest first, once each, and forgets a deleted one', () => {
    const store = memory();
    rememberSession('a', false, store);
    rememberSession('b', false, store);
    rememberSession('a', false, store); // opened again: to the top, not twice
    expect(visitorSessions(store).map((s) => s.token)).toEqual(['a', 'b']);
    forgetSession('a', store);
    expect(visitorSessions(store).map((s) => s.token)).toEqual(['b']);
  });

  it('remembers the demo, so "Open the demo" opens the same copy', () => {
    const store = memory();
    expect(visitorDemo(store)).toBeNull();
    rememberSession('d', true, store);
    rememberSession('d', false, store); // opened later from its link: still the demo
    expect(visitorDemo(store)).toBe('d');
  });

  it('reads a damaged list as empty', () => {
    const store = memory();
    store.setItem('accmocap.sessions', '{not json');
    expect(visitorSessions(store)).toEqual([]);
  });
});
