import { describe, expect, it } from 'vitest';
import { Coverage } from './coverage';
import { StillDetector } from './stillness';
import { WiggleDetector } from './wiggle';

function frame(dirs: [number, number, number][], jitter = 0, k = 0): Float64Array {
  const v = new Float64Array(15);
  dirs.forEach((d, s) => {
    for (let a = 0; a < 3; a++) v[3 * s + a] = d[a]! + jitter * Math.sin(k * 1.7 + s + a);
  });
  return v;
}

const V: [number, number, number][] = Array(5).fill([1, 0, 0]);
const H: [number, number, number][] = Array(5).fill([0, 0, -1]);

describe('StillDetector', () => {
  it('captures a pose after a still second, and the next only once it differs', () => {
    const d = new StillDetector([1, 2], 60);
    let pose = null;
    let k = 0;
    for (; k < 100 && !pose; k++) pose = d.push(frame(V, 0.001, k));
    expect(k).toBe(60);
    expect(pose?.means[0]).toBeCloseTo(1, 2);
    expect(pose?.samples.length).toBe(60 * 2 * 3);
    d.setPrevious(pose!.means);
    // holding the same pose is not the next one
    for (let i = 0; i < 120; i++) expect(d.push(frame(V, 0.001, i))).toBeNull();
    // moving (shaky) restarts the second
    for (let i = 0; i < 30; i++) expect(d.push(frame(H, 0.2, i))).toBeNull();
    let next = null;
    let j = 0;
    for (; j < 100 && !next; j++) next = d.push(frame(H, 0.001, j));
    expect(j).toBe(60);
    expect(next?.means[2]).toBeCloseTo(-1, 2);
  });
});

describe('WiggleDetector', () => {
  it('names the sensor that moves, and none when all are still', () => {
    const w = new WiggleDetector(60);
    let who = -2;
    for (let i = 0; i < 60; i++) who = w.push(frame(V, 0.0001, i));
    expect(who).toBe(-1);
    for (let i = 0; i < 60; i++) {
      const f = frame(V, 0.0001, i);
      f[9] = Math.sin(i / 3); // sensor 3 waves
      who = w.push(f);
    }
    expect(who).toBe(3);
  });
});

describe('Coverage', () => {
  it('fills in as the sensor turns', () => {
    const c = new Coverage();
    c.add(0, 0, -1);
    expect(c.fraction).toBeGreaterThan(0);
    expect(c.fraction).toBeLessThan(0.2);
    for (let i = 0; i < 500; i++) {
      const z = 1 - (2 * i) / 499;
      const r = Math.sqrt(1 - z * z);
      c.add(r * Math.cos(i * 2.4), r * Math.sin(i * 2.4), z);
    }
    expect(c.fraction).toBe(1);
  });
});
