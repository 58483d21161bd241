import { describe, expect, it } from 'vitest';
import { StillDetector } from './stillness';

const frame = (x: number, y: number, z: number) =>
  Float64Array.from({ length: 15 }, (_, i) => [x, y, z][i % 3] as number);

describe('StillDetector: progress never falls back without a reason (issue 12, item 5)', () => {
  it('says "moved" when a held count starts again, and "same_as_before" for the old pose', () => {
    const d = new StillDetector([0], 10);
    for (let i = 0; i < 8; i++) d.push(frame(1, 0, 0));
    expect(d.progress).toBeCloseTo(0.8);
    expect(d.state).toBe('filling');
    d.push(frame(0, 1, 0)); // a jerk: the count starts again
    expect(d.progress).toBeCloseTo(0.1);
    expect(d.state).toBe('moved');
    for (let i = 0; i < 5; i++) d.push(frame(0, 1, 0));
    expect(d.state).toBe('filling'); // holding again
    let pose = null;
    for (let i = 0; i < 10 && !pose; i++) pose = d.push(frame(0, 1, 0));
    expect(pose).not.toBeNull();
    d.setPrevious(pose?.means ?? null);
    for (let i = 0; i < 12; i++) expect(d.push(frame(0, 1, 0))).toBeNull();
    expect(d.progress).toBe(1);
    expect(d.state).toBe('same_as_before'); // full, but it is the pose already taken
  });
});
