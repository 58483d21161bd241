import { describe, expect, it } from 'vitest';
import { inclinationDeg, inclinationDegBatch } from './inclination';

describe('inclinationDeg', () => {
  it('is 0 at g-hat, 180 opposite it and 90 horizontal, whatever the length', () => {
    expect(inclinationDeg(0, 0, -1)).toBe(0);
    expect(inclinationDeg(0, 0, -9.81)).toBe(0);
    expect(inclinationDeg(0, 0, 1)).toBe(180);
    expect(inclinationDeg(0.6, -0.8, 0)).toBe(90);
    expect(inclinationDeg(1, 0, -1)).toBeCloseTo(45, 12);
  });

  it('is NaN for the zero vector, which has no direction', () => {
    expect(inclinationDeg(0, 0, 0)).toBeNaN();
    expect(inclinationDeg(-0, 0, -0)).toBeNaN();
  });
});

describe('inclinationDegBatch', () => {
  it('agrees with the scalar form, triple by triple, in Float32 and Float64', () => {
    const xyz = new Float64Array([0, 0, -1, 1, 0, 0, 0.3, -0.4, 0.5, 0, 0, 0]);
    const out = inclinationDegBatch(xyz, new Float64Array(4));
    for (let i = 0; i < 4; i++) {
      expect(out[i]).toBe(
        inclinationDeg(xyz[3 * i] ?? 0, xyz[3 * i + 1] ?? 0, xyz[3 * i + 2] ?? 0),
      );
    }
    const out32 = inclinationDegBatch(new Float32Array(xyz), new Float32Array(4));
    expect(out32[2]).toBeCloseTo(out[2] ?? 0, 4);
  });

  it('writes into the output it is given and returns it', () => {
    const out = new Float64Array(3).fill(-1);
    expect(inclinationDegBatch(new Float64Array([0, 0, 1]), out)).toBe(out);
    expect(Array.from(out)).toEqual([180, -1, -1]);
  });

  it('refuses partial triples and a short output', () => {
    expect(() => inclinationDegBatch(new Float64Array(4), new Float64Array(2))).toThrow(
      '4 values are not whole xyz triples',
    );
    expect(() => inclinationDegBatch(new Float64Array(6), new Float64Array(1))).toThrow(
      'output holds 1, needs 2',
    );
  });
});
