/** The low-passes retiming runs on every resynthesis (mocap/smoothing.ts). */
import { describe, expect, it } from 'vitest';
import { lowpassZeroPhase, lowpassZeroPhase3 } from './smoothing';

describe('lowpassZeroPhase3', () => {
  it('gives each interleaved channel exactly what a strided lowpassZeroPhase gives it', () => {
    const n = 500;
    const x = Float64Array.from({ length: 3 * n }, (_, j) => {
      const i = Math.floor(j / 3);
      const c = j % 3;
      return Math.sin(0.07 * i * (c + 1)) + 0.3 * Math.cos(1.9 * i + c) + (c === 2 ? 1 : 0);
    });
    const strided = Float64Array.from(x);
    for (let c = 0; c < 3; c++) lowpassZeroPhase(strided, 1.5, 60, n, c, 3);
    const together = lowpassZeroPhase3(Float64Array.from(x), 1.5, 60);
    expect(Array.from(together)).toEqual(Array.from(strided));
    // and it did filter: the 0.3 ripple at 1.9 rad/frame (18 Hz) is gone
    expect(Math.abs((together[3 * 250] as number) - Math.sin(0.07 * 250))).toBeLessThan(0.05);
  });
});
