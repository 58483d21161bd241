import { describe, expect, it } from 'vitest';
import { parseWavHeader, readWav } from './wav';

/** A canonical 44-byte-header WAV with the given fmt fields and raw audio bytes. */
function wavBytes(opts: {
  formatCode?: number;
  channels?: number;
  sampleRateHz?: number;
  bits?: number;
  audio: Uint8Array;
  dataSize?: number;
}): Uint8Array {
  const { formatCode = 1, channels = 1, sampleRateHz = 8000, bits = 16, audio } = opts;
  const out = new Uint8Array(44 + audio.length);
  const v = new DataView(out.buffer);
  const ascii = (at: number, s: string) =>
    [...s].forEach((c, i) => v.setUint8(at + i, c.charCodeAt(0)));
  const block = channels * (bits / 8);
  ascii(0, 'RIFF');
  v.setUint32(4, 36 + audio.length, true);
  ascii(8, 'WAVE');
  ascii(12, 'fmt ');
  v.setUint32(16, 16, true);
  v.setUint16(20, formatCode, true);
  v.setUint16(22, channels, true);
  v.setUint32(24, sampleRateHz, true);
  v.setUint32(28, sampleRateHz * block, true);
  v.setUint16(32, block, true);
  v.setUint16(34, bits, true);
  ascii(36, 'data');
  v.setUint32(40, opts.dataSize ?? audio.length, true);
  out.set(audio, 44);
  return out;
}

function int16(...values: number[]): Uint8Array {
  return new Uint8Array(new Int16Array(values).buffer);
}

describe('readWav', () => {
  it('splits interleaved stereo into one array per channel, in full-scale units', () => {
    const wav = readWav(wavBytes({ channels: 2, audio: int16(-32768, 16384, 0, -1) }));
    expect(wav.channels).toBe(2);
    expect(wav.frames).toBe(2);
    expect(Array.from(wav.data[0] ?? [])).toEqual([-1, 0]);
    expect(Array.from(wav.data[1] ?? [])).toEqual([0.5, -1 / 32768]);
  });

  it('reads 24-bit negative samples with their sign', () => {
    // -2 as 24-bit little-endian two's complement, then +2^22.
    const wav = readWav(
      wavBytes({ bits: 24, audio: new Uint8Array([0xfe, 0xff, 0xff, 0, 0, 0x40]) }),
    );
    expect(Array.from(wav.data[0] ?? [])).toEqual([-2 / 8388608, 0.5]);
  });

  it('ignores a trailing partial frame', () => {
    const wav = readWav(wavBytes({ channels: 2, audio: new Uint8Array([0, 0, 0, 0, 0, 0]) }));
    expect(wav.frames).toBe(1);
  });

  it('accepts an ArrayBuffer and a Uint8Array that is a window into a larger buffer', () => {
    const bytes = wavBytes({ audio: int16(8192) });
    const padded = new Uint8Array(bytes.length + 3);
    padded.set(bytes, 3);
    expect(readWav(padded.subarray(3)).data[0]?.[0]).toBe(0.25);
    expect(readWav(bytes.slice().buffer).data[0]?.[0]).toBe(0.25);
  });
});

describe('parseWavHeader', () => {
  it('reports the layout from the first bytes and the file size alone', () => {
    const whole = wavBytes({ channels: 2, sampleRateHz: 44100, audio: new Uint8Array(4000) });
    const info = parseWavHeader(whole.subarray(0, 64), whole.length);
    expect(info).toMatchObject({
      sampleRateHz: 44100,
      channels: 2,
      frames: 1000,
      encoding: 'pcm',
      bitsPerSample: 16,
      dataOffsetBytes: 44,
      dataBytes: 4000,
    });
  });

  it('reads to the end of the file when a streaming recorder left the size unknown', () => {
    const whole = wavBytes({ audio: new Uint8Array(200), dataSize: 0xffffffff });
    expect(parseWavHeader(whole).frames).toBe(100);
  });

  it('says a file is truncated, with both sizes', () => {
    const whole = wavBytes({ audio: new Uint8Array(100), dataSize: 1000 });
    expect(() => parseWavHeader(whole)).toThrow(
      'truncated WAV: header says 1000 bytes of audio, file has 100',
    );
  });

  it('says what a non-WAV file is not', () => {
    const text = new TextEncoder().encode('ID3\u0004 this is an mp3, not a wav');
    expect(() => parseWavHeader(text)).toThrow('not a WAV file: it starts with "ID3?", not "RIFF"');
    expect(() => parseWavHeader(new Uint8Array(3))).toThrow('not a WAV file: only 3 bytes');
    const avi = wavBytes({ audio: new Uint8Array(2) });
    avi.set([0x41, 0x56, 0x49, 0x20], 8); // "AVI "
    expect(() => parseWavHeader(avi)).toThrow('not a WAV file: a RIFF file of type "AVI "');
  });

  it('names an unsupported encoding and what to do instead', () => {
    expect(() =>
      parseWavHeader(wavBytes({ formatCode: 7, bits: 8, audio: new Uint8Array(2) })),
    ).toThrow('unsupported WAV encoding: mu-law; save the recording as PCM (8-32 bit) or float');
    expect(() => parseWavHeader(wavBytes({ bits: 12, audio: new Uint8Array(2) }))).toThrow(
      'unsupported WAV encoding: 12-bit pcm',
    );
    expect(() =>
      parseWavHeader(wavBytes({ formatCode: 3, bits: 16, audio: new Uint8Array(2) })),
    ).toThrow('unsupported WAV encoding: 16-bit float');
  });

  it('asks for more of the file when the data chunk is beyond the bytes given', () => {
    const whole = wavBytes({ audio: new Uint8Array(100) });
    expect(() => parseWavHeader(whole.subarray(0, 36), whole.length)).toThrow(
      'no audio (data chunk) in the first 36 bytes',
    );
  });

  it('finds no data chunk in a header-only file', () => {
    const whole = wavBytes({ audio: new Uint8Array(0) });
    expect(() => parseWavHeader(whole.subarray(0, 36))).toThrow('not a WAV file: no data chunk');
  });
});
