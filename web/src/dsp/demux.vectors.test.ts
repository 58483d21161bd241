/**
 * The demux.decode vectors (shared/vectors/demux.decode, from the Python decoder) through the
 * Demultiplexer, with the largest deviation reported per vector. The general runner
 * (src/vectors.test.ts) checks the same vectors value by value.
 */
import { readdirSync, readFileSync } from 'node:fs';
import { describe, expect, it } from 'vitest';
import { VECTOR_KINDS } from '../vectorKinds';

const DIR = new URL('../../../shared/vectors/', import.meta.url);
const KIND = 'demux.decode';

interface Expected {
  frames: number;
  refused: boolean;
  start_edge: string;
  data_polarity_from: string;
  t_s: number[];
  values: number[][];
  flags: number[];
  swapped_channels: boolean;
  sync_polarity: string;
  data_polarity: string;
  coupling_order: number;
  ringing_corrected: boolean;
  gaps: number;
}

const files = readdirSync(new URL(`${KIND}/`, DIR))
  .filter((f) => f.endsWith('.json'))
  .sort();

describe('demux.decode vectors', () => {
  it('are all here', () => {
    expect(files.length).toBe(12);
  });

  it.each(files)('%s: the same frames as the Python decoder', (file) => {
    const vector = JSON.parse(readFileSync(new URL(`${KIND}/${file}`, DIR), 'utf8')) as {
      input: Record<string, unknown>;
      expected: Expected;
      tolerance: { abs: number };
    };
    const adapter = VECTOR_KINDS[KIND];
    if (!adapter) throw new Error(`no adapter for ${KIND}`);
    const got = adapter(vector.input, {
      readFile: (p) => new Uint8Array(readFileSync(new URL(p, DIR))),
    }) as unknown as Expected;
    const e = vector.expected;
    expect(got.refused).toBe(e.refused);
    expect(got.frames).toBe(e.frames);
    if (e.refused) return; // too still to tell the start edge, on both sides
    expect(got.start_edge).toBe(e.start_edge);
    expect(got.data_polarity_from).toBe(e.data_polarity_from);
    expect(got.flags).toEqual(e.flags);
    expect(got.gaps).toBe(e.gaps);
    expect(got.swapped_channels).toBe(e.swapped_channels);
    expect(got.sync_polarity).toBe(e.sync_polarity);
    expect(got.data_polarity).toBe(e.data_polarity);
    expect(got.coupling_order).toBe(e.coupling_order);
    expect(got.ringing_corrected).toBe(e.ringing_corrected);
    let worstValue = 0;
    let worstT = 0;
    e.values.forEach((row, f) => {
      worstT = Math.max(worstT, Math.abs((got.t_s[f] as number) - (e.t_s[f] as number)));
      row.forEach((v, k) => {
        worstValue = Math.max(worstValue, Math.abs((got.values[f]?.[k] as number) - v));
      });
    });
    console.log(
      `${file}: ${e.frames} frames, worst value ${worstValue.toExponential(2)} FS, worst t ${worstT.toExponential(2)} s`,
    );
    expect(worstValue).toBeLessThanOrEqual(vector.tolerance.abs);
    expect(worstT).toBeLessThanOrEqual(vector.tolerance.abs);
  });
});
