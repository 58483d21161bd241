import { describe, expect, it } from 'vitest';
import { heightsText, significant } from './numbers';

describe('significant', () => {
  it('keeps what a small residual knows instead of rounding it to zero', () => {
    expect(significant(0.00043)).toBe('0.00043');
    expect(significant(0.000434)).toBe('0.00043');
    expect(significant(0.0125)).toBe('0.013');
    expect(significant(1.234)).toBe('1.2');
    expect(significant(123.4)).toBe('123');
    expect(significant(0)).toBe('0');
  });
});

describe('heightsText', () => {
  it('says where the figure stands, to the centimetre', () => {
    expect(heightsText({ rootM: 0.934, lowestM: 0.0001 }, true)).toBe(
      'root 0.93 m · lowest joint on the ground',
    );
    expect(heightsText({ rootM: 1, lowestM: 0.12 }, false)).toBe(
      'root 1.00 m · lowest joint 0.12 m above the ground',
    );
    expect(heightsText({ rootM: 0.8, lowestM: -0.05 }, false)).toBe(
      'root 0.80 m · lowest joint 0.05 m below the ground',
    );
  });
});
