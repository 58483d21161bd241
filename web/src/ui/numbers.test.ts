import { describe, expect, it } from 'vitest';
import { significant } from './numbers';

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
