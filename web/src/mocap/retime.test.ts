/**
 * The peak timeline's maths as the UI uses it: a smooth warp never runs backwards and passes
 * through every pair, crossing pairs are refused, a pin overrides the proposals it would
 * cross, peaks are found where the bumps are. (The twins' equality is in src/vectors.test.ts.)
 */
import { describe, expect, it } from 'vitest';
import { mergePins, proposePairs } from './pairs';
import { findCurvePeaks } from './peaks';
import { dtwWarpFromCurves } from './dtw';
import { checkKnots, linearWarp, SmoothWarp } from './warp';

describe('warps', () => {
  const kt = [0, 1, 1.2, 4];
  const ks = [0, 3, 3.1, 9]; // a sudden change of speed

  it('pass through the pairs, hold the ends and never run backwards', () => {
    const smooth = new SmoothWarp(kt, ks);
    let last = -Infinity;
    for (let t = -1; t <= 5; t += 0.001) {
      const s = smooth.at(t);
      expect(s).toBeGreaterThanOrEqual(last);
      last = s;
    }
    kt.forEach((t, i) => {
      expect(smooth.at(t)).toBeCloseTo(ks[i] as number, 12);
      expect(linearWarp(kt, ks, t)).toBeCloseTo(ks[i] as number, 12);
    });
    expect(smooth.at(-3)).toBe(0);
    expect(linearWarp(kt, ks, 7)).toBe(9);
  });

  it('refuse pairs that cross', () => {
    expect(() => checkKnots([0, 2, 1, 3], [0, 1, 2, 3])).toThrow(/cross/);
    expect(() => new SmoothWarp([0, 1], [1, 0])).toThrow(/cross/);
  });
});

describe('pairs', () => {
  it('match shifted peaks in order and skip a stray', () => {
    const take = Array.from({ length: 15 }, (_, i) => 1 + 0.6 * i);
    const anim = [...take.map((t) => t + 0.07), 3.31].sort((a, b) => a - b);
    const pairs = proposePairs(
      take,
      take.map(() => 1),
      anim,
      anim.map(() => 1),
      0.2,
    );
    expect(pairs).toHaveLength(take.length);
    expect(pairs.map(([, j]) => anim[j])).not.toContain(3.31);
  });

  it('let a pin override the proposals it would cross', () => {
    const merged = mergePins(
      [
        [1, 1],
        [2, 2],
        [3, 3],
      ],
      [[2.5, 1.8]],
      0.1,
    );
    expect(merged.map((p) => [p.take_t, p.source_t, p.pinned])).toEqual([
      [1, 1, false],
      [2.5, 1.8, true],
      [3, 3, false],
    ]);
  });
});

describe('peaks', () => {
  it('are found at the bumps of a noisy curve', () => {
    const fs = 60;
    const centres = [1, 2.5, 4, 5.5];
    let seed = 7;
    const noise = (): number => {
      seed = (seed * 16807) % 2147483647;
      return (seed / 2147483647 - 0.5) * 0.04;
    };
    const x = Array.from({ length: 420 }, (_, i) => {
      const t = i / fs;
      return (
        centres.reduce((a, c) => a + 0.5 * Math.exp(-0.5 * ((t - c) / 0.08) ** 2), 0) + noise()
      );
    });
    const pk = findCurvePeaks(x, fs);
    expect(pk.tS).toHaveLength(4);
    pk.tS.forEach((t, i) => expect(Math.abs(t - (centres[i] as number))).toBeLessThan(2 / fs));
  });
});

describe('dtw warp from curves', () => {
  const fs = 60;
  const n = 360;
  const t = Float64Array.from({ length: n }, (_, i) => i / fs);
  const S = 8;
  const bump = (x: number, centres: number[]): number =>
    centres.reduce((a, c) => a + Math.exp(-0.5 * ((x - c) / 0.1) ** 2), 0);
  const centres = [0.7, 1.6, 2.4, 3.5, 4.3, 5.6, 6.4, 7.3];
  // the truth: the clip's source time 2 s per take second from 1 s, the current guess 1.1 s late
  const truth = (x: number): number => Math.min(Math.max(2 * (x - 1), 0), S);
  const guess = (x: number): number => Math.min(Math.max(2 * (x - 1.1), 0), S);
  const measured = [t.map((x) => bump(truth(x), centres))];
  const sourceT = t.map(guess);
  const shown = (s: Float64Array): Float64Array[] => [s.map((x) => bump(x, centres))];

  it('finds the true timing within a frame and passes through a pin exactly', () => {
    const pins: [number, number][] = [[3.0, 4.0]];
    const w = dtwWarpFromCurves(t, measured, shown(sourceT), sourceT, S, pins, 0.3, {
      resynthesise: shown,
    });
    expect(w.passes).toBeGreaterThan(0);
    for (let i = 1; i < w.takeT.length; i++) {
      expect(w.takeT[i]).toBeGreaterThan(w.takeT[i - 1] as number);
      expect(w.sourceT[i]).toBeGreaterThan(w.sourceT[i - 1] as number);
    }
    const pinAt = Array.from(w.takeT).indexOf(3.0);
    expect(w.sourceT[pinAt]).toBe(4.0);
    for (const c of [2.4, 3.5, 5.6]) {
      const take = 1 + c / 2; // where the take shows the clip's peak at source c
      expect(Math.abs(linearWarp(w.takeT, w.sourceT, take) - c)).toBeLessThan(2 / fs);
    }
  });

  it('reaches the clip end by latestEndS (a take still after its motion)', () => {
    const free = dtwWarpFromCurves(t, measured, shown(sourceT), sourceT, S, [], 0.3);
    const end = free.takeT[free.takeT.length - 1] as number;
    const bound = end - 0.15;
    const w = dtwWarpFromCurves(t, measured, shown(sourceT), sourceT, S, [], 0.3, {
      latestEndS: bound,
    });
    expect(w.takeT[w.takeT.length - 1]).toBeLessThanOrEqual(bound + 0.5 / fs);
    expect(w.sourceT[w.sourceT.length - 1]).toBe(S);
  });
});
