import { describe, expect, it } from 'vitest';
import { ChannelComparer, MONO_MESSAGE } from './monoCheck';

const RATE = 8000;

function quanta(c: ChannelComparer, seconds: number, make: (n: number) => [number, number]) {
  const left = new Float32Array(128);
  const right = new Float32Array(128);
  for (let q = 0; q < (seconds * RATE) / 128; q++) {
    for (let i = 0; i < 128; i++) [left[i], right[i]] = make(q * 128 + i);
    c.add(left, right);
  }
}

describe('the mono check', () => {
  it('calls a copied channel mono after one second, and says what to do', () => {
    const c = new ChannelComparer(RATE);
    quanta(c, 0.5, (n) => [Math.sin(n / 5), Math.sin(n / 5)]);
    expect(c.verdict).toBe('unknown'); // not yet a second
    quanta(c, 0.6, (n) => [Math.sin(n / 5), Math.sin(n / 5)]);
    expect(c.verdict).toBe('mono');
    expect(MONO_MESSAGE).toBe(
      'this browser gave a mono input: pick the line-in and make sure it is set to stereo',
    );
  });

  it('calls the board signal stereo at once', () => {
    const c = new ChannelComparer(RATE);
    quanta(c, 128 / RATE, (n) => [0.3 * Math.sin(n / 5), n % 133 < 66 ? -0.4 : 0.4]);
    expect(c.verdict).toBe('stereo');
  });

  it('keeps waiting through silence (the board may not be plugged in yet)', () => {
    const c = new ChannelComparer(RATE);
    quanta(c, 3, () => [0, 0]);
    expect(c.verdict).toBe('unknown');
  });

  it('does not change its mind once decided', () => {
    const c = new ChannelComparer(RATE);
    quanta(c, 0.1, (n) => [Math.sin(n), -Math.sin(n)]);
    quanta(c, 2, (n) => [Math.sin(n), Math.sin(n)]);
    expect(c.verdict).toBe('stereo');
  });
});
