/** The peak timeline's curves and time map: what the tracks draw and what playback reads. */
import { describe, expect, it } from 'vitest';
import { findCurvePeaks } from './peaks';
import {
  inverseAt,
  pointsAt,
  pointsCurveG,
  sampleWarp,
  sensorPoints,
  takeCurveG,
  TIME_MAP_HZ,
} from './retimeCurves';
import { SmoothWarp } from './warp';

/** One bone of 0.6 m from (0, 0, 1) swinging about y: angle(t), as (x, y, z, w) per frame. */
function swing(angle: (t: number) => number, fps: number, frames: number): Float32Array {
  const q = new Float32Array(4 * frames);
  for (let f = 0; f < frames; f++) {
    const a = angle(f / fps);
    q[4 * f + 1] = Math.sin(a / 2);
    q[4 * f + 3] = Math.cos(a / 2);
  }
  return q;
}
const SHAPE = { parents: [-1], lengthM: [0.6], offsetM: [0, 0, 0], rootM: [0, 0, 1] };

describe('retiming curves', () => {
  it('put the sensor half-way along its bone, where the rotation takes it', () => {
    const q = swing(() => -Math.PI / 2, 30, 2); // x turned to +z
    const p = sensorPoints(q, 2, SHAPE, [0]);
    expect(Array.from(p.slice(0, 3)).map((v) => +v.toFixed(6))).toEqual([0, 0, 1.3]);
  });

  it('read 0 for a still point and ω²r/g for a point going round', () => {
    const fps = 120;
    const still = sensorPoints(swing(() => 0.3, fps, 60), 60, SHAPE, [0]);
    expect(Math.max(...pointsCurveG(still, 1, fps).map(Math.abs))).toBeLessThan(1e-9);
    const w = 2 * Math.PI; // rad/s, in the horizontal plane: no gravity along the circle
    const q = new Float32Array(4 * 240);
    for (let f = 0; f < 240; f++) {
      q[4 * f + 2] = Math.sin((w * f) / fps / 2);
      q[4 * f + 3] = Math.cos((w * f) / fps / 2);
    }
    const c = pointsCurveG(sensorPoints(q, 240, SHAPE, [0]), 1, fps);
    const a = (w * w * 0.3) / 9.80665; // centripetal, g, at 0.3 m
    expect(c[100] as number).toBeCloseTo(Math.sqrt(1 + a * a) - 1, 3);
  });

  it('resample the points at warped clip times', () => {
    const p = Float64Array.from([0, 0, 0, 3, 0, 0, 6, 0, 0]); // one point, 3 frames at 1 fps
    expect(Array.from(pointsAt(p, 1, 1, [0.5, 1.5, 9]))).toEqual([1.5, 0, 0, 4.5, 0, 0, 6, 0, 0]);
  });

  it('sum |a| − 1 over the chosen sensors', () => {
    const cols = Array.from({ length: 15 }, () => Float32Array.from([0, 0]));
    cols[2] = Float32Array.from([1, 2]); // sensor 0: 1 g then 2 g
    cols[5] = Float32Array.from([1, 1.5]); // sensor 1
    expect(Array.from(takeCurveG(cols, 2, [0, 1]))).toEqual([0, 1.5]);
    expect(Array.from(takeCurveG(cols, 2, [0]))).toEqual([0, 1]);
  });

  it('sample a smooth warp through every knot, monotone, at the map rate', () => {
    const kt = [10, 11.03, 13, 16];
    const ks = [0, 3, 4, 9];
    const m = sampleWarp('smooth', kt, ks);
    const w = new SmoothWarp(kt, ks);
    for (const [i, t] of kt.entries()) {
      const k = m.take_t.indexOf(t);
      expect(k).toBeGreaterThanOrEqual(0);
      expect(m.source_t[k]).toBeCloseTo(ks[i] as number, 12);
    }
    expect(m.take_t.length).toBe(6 * TIME_MAP_HZ + 1 + 1); // the grid and the off-grid knot
    for (let i = 1; i < m.take_t.length; i++) {
      expect(m.take_t[i] as number).toBeGreaterThan(m.take_t[i - 1] as number);
      expect(m.source_t[i] as number).toBeGreaterThanOrEqual(m.source_t[i - 1] as number);
    }
    expect(m.source_t[50]).toBeCloseTo(w.at(m.take_t[50] as number), 12);
    expect(sampleWarp('linear', kt, ks)).toEqual({ take_t: kt, source_t: ks });
    expect(inverseAt(sampleWarp('linear', kt, ks), 3.5)).toBeCloseTo(12.015, 12);
  });

  it('give peaks where a swinging arm turns back', () => {
    const fps = 60;
    const frames = 6 * fps;
    const q = swing((t) => 0.8 * Math.sin(2 * Math.PI * 0.5 * t), fps, frames);
    const c = pointsCurveG(sensorPoints(q, frames, SHAPE, [0]), 1, fps);
    const pk = findCurvePeaks(c, fps);
    expect(pk.tS.length).toBeGreaterThanOrEqual(4); // twice per 2 s cycle, at least
  });
});
