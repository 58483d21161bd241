import { describe, expect, it } from 'vitest';
import { emptyDocument, playedTake, withTake } from './document';
import { movedTake, withTakeRole, withoutTake } from './takes';

describe('a session’s takes', () => {
  const doc = ['sweep', 'cal', 'walk', 'jump'].reduce(
    (d, id) => withTake(d, id, 'motion'),
    emptyDocument('t'),
  );
  const ids = (d: typeof doc) => d.takes.map((t) => t.recording_id);

  it('hold any number, reorder within the list, change role', () => {
    expect(ids(movedTake(doc, 'walk', -1))).toEqual(['sweep', 'walk', 'cal', 'jump']);
    expect(ids(movedTake(doc, 'sweep', -1))).toEqual(ids(doc)); // already first
    expect(ids(movedTake(doc, 'sweep', 10))).toEqual(['cal', 'walk', 'jump', 'sweep']);
    const roles = withTakeRole(doc, 'sweep', 'range_sweep').takes.map((t) => t.role);
    expect(roles).toEqual(['range_sweep', 'motion', 'motion', 'motion']);
  });

  it('removing the played take plays the last motion take instead', () => {
    const playing = { ...doc, active_take: 'walk' };
    const d = withoutTake(playing, 'walk');
    expect(ids(d)).toEqual(['sweep', 'cal', 'jump']);
    expect(playedTake(d)).toBe('jump');
  });
});
