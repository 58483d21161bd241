import { describe, expect, it } from 'vitest';
import { sameComments, type Comment } from './comments';

const c = (id: string, t_s: number, text = 'the elbow drifts', author: string | null = null): Comment => ({
  id,
  t_s,
  text,
  author,
  created_at: '2026-12-01T12:00:00Z',
});

describe('sameComments', () => {
  it('a refresh that brings the same comments keeps the list (nothing laid out again)', () => {
    const had = [c('a', 1), c('b', 2, 'too fast', 'Ana')];
    expect(sameComments(had, had.map((x) => ({ ...x })))).toBe(true);
  });

  it('a comment added, deleted, edited or moved is a change', () => {
    const had = [c('a', 1), c('b', 2)];
    expect(sameComments(had, [...had, c('c', 3)])).toBe(false);
    expect(sameComments(had, [had[0]!])).toBe(false);
    expect(sameComments(had, [had[0]!, c('b', 2, 'changed')])).toBe(false);
    expect(sameComments(had, [had[0]!, c('b', 2.5)])).toBe(false);
    expect(sameComments(had, [had[0]!, c('b', 2, 'the elbow drifts', 'Ana')])).toBe(false);
  });
});
