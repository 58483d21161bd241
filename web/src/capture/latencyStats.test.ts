import { describe, expect, it } from 'vitest';
import { LatencyStats } from './latencyStats';

describe('frame latency statistics', () => {
  it('gives median, 95th percentile and worst of the window', () => {
    const s = new LatencyStats(100);
    for (let i = 1; i <= 100; i++) s.add(i);
    expect(s.summary()).toEqual({ count: 100, medianMs: 51, p95Ms: 96, maxMs: 100 });
  });

  it('keeps only the newest values, and nothing before the first', () => {
    const s = new LatencyStats(4);
    expect(s.summary()).toBeNull();
    [100, 100, 1, 2, 3, 4, NaN].forEach((v) => s.add(v));
    expect(s.summary()).toEqual({ count: 4, medianMs: 3, p95Ms: 4, maxMs: 4 });
  });
});
