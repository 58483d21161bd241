import { describe, expect, it } from 'vitest';
import { parseWavHeader, readWav } from '../dsp/wav';
import {
  BLOCK_ALIGN_BYTES,
  SIZE_UNKNOWN,
  WAV_HEADER_BYTES,
  chunkBytesFor,
  interleaveInt16,
  secondsInWav,
  wavHeader,
} from './wavStream';

/** What the server receives: the header, then the PCM of every worklet message, in order. */
function streamBytes(sampleRateHz: number, blocks: Int16Array[]): Uint8Array {
  const header = wavHeader(sampleRateHz);
  const pcmBytes = blocks.reduce((n, b) => n + b.byteLength, 0);
  const out = new Uint8Array(header.length + pcmBytes);
  out.set(header, 0);
  let at = header.length;
  for (const b of blocks) {
    out.set(new Uint8Array(b.buffer, b.byteOffset, b.byteLength), at);
    at += b.byteLength;
  }
  return out;
}

describe('the live take as a streaming WAV', () => {
  it('starts with a 44-byte 16-bit stereo header whose sizes say "unknown"', () => {
    const header = wavHeader(44100);
    expect(header.length).toBe(WAV_HEADER_BYTES);
    const view = new DataView(header.buffer);
    expect(view.getUint32(4, true)).toBe(SIZE_UNKNOWN);
    expect(view.getUint32(40, true)).toBe(SIZE_UNKNOWN);
    // Read like a file cut off mid-take: as many frames as the bytes hold.
    const info = parseWavHeader(header, WAV_HEADER_BYTES + 4 * 1000);
    expect(info).toMatchObject({
      sampleRateHz: 44100,
      channels: 2,
      bitsPerSample: 16,
      encoding: 'pcm',
      frames: 1000,
      dataOffsetBytes: WAV_HEADER_BYTES,
    });
  });

  it('writes real sizes when it is told them', () => {
    const view = new DataView(wavHeader(48000, 400).buffer);
    expect(view.getUint32(4, true)).toBe(436);
    expect(view.getUint32(40, true)).toBe(400);
    expect(view.getUint32(28, true)).toBe(48000 * 4);
  });

  it('refuses a sample rate that is not a whole number', () => {
    expect(() => wavHeader(44100.5)).toThrow(/whole, positive sample rate/);
  });

  it('interleaves left and right and rounds to 16 bits, clipping past full scale', () => {
    const left = Float32Array.of(0, 0.5, -1, 1.5);
    const right = Float32Array.of(1, -0.25, -2, 1 / 32768);
    const out = new Int16Array(8);
    expect(interleaveInt16(left, right, out, 0)).toBe(8);
    expect(Array.from(out)).toEqual([0, 32767, 16384, -8192, -32768, -32768, 32767, 1]);
  });

  it('round-trips: the decoded stream holds the captured samples to 1/32768', () => {
    const rate = 22050;
    const quanta = 40; // 40 render quanta of 128 samples, posted in blocks of 10
    const blocks: Int16Array[] = [];
    const left = new Float32Array(128);
    const right = new Float32Array(128);
    let block = new Int16Array(10 * 128 * 2);
    let used = 0;
    for (let q = 0; q < quanta; q++) {
      for (let i = 0; i < 128; i++) {
        const n = q * 128 + i;
        left[i] = 0.4 * Math.sin(n / 7);
        right[i] = n % 735 < 368 ? -0.3 : 0.3; // a sync-like square wave
      }
      used = interleaveInt16(left, right, block, used);
      if (used === block.length) {
        blocks.push(block);
        block = new Int16Array(10 * 128 * 2);
        used = 0;
      }
    }
    const wav = readWav(streamBytes(rate, blocks));
    expect(wav.frames).toBe(quanta * 128);
    expect(wav.sampleRateHz).toBe(rate);
    const n = 3000;
    expect(Math.abs((wav.data[0]?.[n] ?? 9) - 0.4 * Math.sin(n / 7))).toBeLessThan(1 / 32768);
    expect(wav.data[1]?.[n]).toBeCloseTo(n % 735 < 368 ? -0.3 : 0.3, 4);
  });

  it('cuts tus chunks on whole stereo sample frames', () => {
    expect(chunkBytesFor(44100, 2)).toBe(88200 * BLOCK_ALIGN_BYTES);
    expect(chunkBytesFor(22050, 0.3) % BLOCK_ALIGN_BYTES).toBe(0);
    expect(chunkBytesFor(8000, 0)).toBe(BLOCK_ALIGN_BYTES);
  });

  it('says how many seconds of audio the server holds', () => {
    expect(secondsInWav(WAV_HEADER_BYTES + 44100 * 4 * 3, 44100)).toBe(3);
    expect(secondsInWav(10, 44100)).toBe(0);
    expect(secondsInWav(WAV_HEADER_BYTES + 6, 1)).toBe(1); // a half frame does not count
  });
});
