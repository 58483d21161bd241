/**
 * A pure RIFF/WAVE reader: PCM integer (8, 16, 24, 32 bit) and IEEE float (32, 64 bit), plain
 * or WAVE_FORMAT_EXTENSIBLE, any channel count, little-endian ("RIFF") only.
 *
 * Two entry points:
 * - parseWavHeader(head, fileBytes) reads only the chunks before the audio, so the upload page
 *   can check an hour-long recording from its first few kilobytes and its size.
 * - readWav(bytes) decodes everything: `data[c][i]` is channel c, frame i, as a float in
 *   full-scale units (integers are divided by 2^(bits-1); 8-bit is unsigned around 128), the
 *   same values as soundfile's / libsndfile's float reading. One Float32Array per channel,
 *   because the decoder treats the data and sync channels separately (DESIGN.md section 1).
 *
 * Errors are plain `Error`s whose message a person can act on.
 */

/** How the samples are stored. */
export type WavEncoding = 'pcm' | 'float';

export interface WavInfo {
  sampleRateHz: number; // Hz
  channels: number;
  frames: number; // complete frames of audio the file holds
  encoding: WavEncoding;
  bitsPerSample: number; // container bits of one sample of one channel
  blockAlignBytes: number; // bytes of one frame, all channels
  dataOffsetBytes: number; // where the audio starts in the file
  dataBytes: number; // bytes of audio the header announces
}

export interface WavAudio extends WavInfo {
  data: Float32Array[]; // data[channel][frame], full-scale units
}

const WAVE_FORMAT_PCM = 0x0001;
const WAVE_FORMAT_IEEE_FLOAT = 0x0003;
const WAVE_FORMAT_EXTENSIBLE = 0xfffe;
// Streaming recorders write this as the data size until they finish the file.
const SIZE_UNKNOWN = 0xffffffff;

const FORMAT_NAMES: Record<number, string> = {
  0x0002: 'Microsoft ADPCM',
  0x0006: 'A-law',
  0x0007: 'mu-law',
  0x0011: 'IMA ADPCM',
  0x0055: 'MP3',
};

const SUPPORTED: Record<WavEncoding, readonly number[]> = {
  pcm: [8, 16, 24, 32],
  float: [32, 64],
};

function fourcc(view: DataView, offset: number): string {
  let s = '';
  for (let i = 0; i < 4; i++) {
    const c = view.getUint8(offset + i);
    s += c >= 0x20 && c < 0x7f ? String.fromCharCode(c) : '?';
  }
  return s;
}

function asView(bytes: Uint8Array | ArrayBuffer): DataView {
  return bytes instanceof Uint8Array
    ? new DataView(bytes.buffer, bytes.byteOffset, bytes.byteLength)
    : new DataView(bytes);
}

interface Format {
  encoding: WavEncoding;
  channels: number;
  sampleRateHz: number;
  bitsPerSample: number;
  blockAlignBytes: number;
}

function readFormat(view: DataView, offset: number, size: number): Format {
  if (size < 16) throw new Error(`not a WAV file: its fmt chunk is ${size} bytes, needs 16`);
  let code = view.getUint16(offset, true);
  const channels = view.getUint16(offset + 2, true);
  const sampleRateHz = view.getUint32(offset + 4, true);
  const blockAlignBytes = view.getUint16(offset + 12, true);
  const bitsPerSample = view.getUint16(offset + 14, true);
  if (code === WAVE_FORMAT_EXTENSIBLE) {
    if (size < 40) throw new Error('not a WAV file: extensible fmt chunk shorter than 40 bytes');
    // The sub-format GUID starts with the plain format code.
    code = view.getUint16(offset + 24, true);
  }
  let encoding: WavEncoding;
  if (code === WAVE_FORMAT_PCM) encoding = 'pcm';
  else if (code === WAVE_FORMAT_IEEE_FLOAT) encoding = 'float';
  else {
    const name = FORMAT_NAMES[code] ?? `format code 0x${code.toString(16).padStart(4, '0')}`;
    throw new Error(
      `unsupported WAV encoding: ${name}; save the recording as PCM (8-32 bit) or float`,
    );
  }
  if (!SUPPORTED[encoding].includes(bitsPerSample)) {
    throw new Error(
      `unsupported WAV encoding: ${bitsPerSample}-bit ${encoding}; ` +
        `supported are ${SUPPORTED[encoding].join(', ')}-bit`,
    );
  }
  if (channels === 0) throw new Error('not a WAV file: its header says 0 channels');
  if (sampleRateHz === 0) throw new Error('not a WAV file: its header says 0 Hz');
  if (blockAlignBytes !== channels * (bitsPerSample / 8)) {
    throw new Error(
      `not a WAV file: block size ${blockAlignBytes} bytes does not fit ` +
        `${channels} channels of ${bitsPerSample} bits`,
    );
  }
  return { encoding, channels, sampleRateHz, bitsPerSample, blockAlignBytes };
}

/**
 * Reads the header of a WAV file from its first bytes.
 *
 * @param head the file, or at least its beginning up to the data chunk's header
 * @param fileBytes the whole file's size in bytes (defaults to head's length)
 * @throws Error "not a WAV file: ...", "unsupported WAV encoding: ...",
 *   "truncated WAV: header says N bytes of audio, file has M"
 */
export function parseWavHeader(head: Uint8Array | ArrayBuffer, fileBytes?: number): WavInfo {
  const view = asView(head);
  const total = fileBytes ?? view.byteLength;
  if (view.byteLength < 12) {
    throw new Error(`not a WAV file: only ${view.byteLength} bytes, a WAV header needs 44`);
  }
  const riff = fourcc(view, 0);
  if (riff === 'RIFX') throw new Error('unsupported WAV encoding: big-endian (RIFX) WAV');
  if (riff === 'RF64') throw new Error('unsupported WAV encoding: RF64 (WAV over 4 GB)');
  if (riff !== 'RIFF') throw new Error(`not a WAV file: it starts with "${riff}", not "RIFF"`);
  const wave = fourcc(view, 8);
  if (wave !== 'WAVE') throw new Error(`not a WAV file: a RIFF file of type "${wave}"`);

  let format: Format | undefined;
  let offset = 12;
  while (offset + 8 <= view.byteLength) {
    const id = fourcc(view, offset);
    const size = view.getUint32(offset + 4, true);
    const body = offset + 8;
    if (id === 'fmt ') {
      if (body + Math.min(size, 40) > view.byteLength) break;
      format = readFormat(view, body, size);
    } else if (id === 'data') {
      if (!format) throw new Error('not a WAV file: the audio comes before its format (fmt) chunk');
      const available = Math.max(0, total - body);
      const dataBytes = size === SIZE_UNKNOWN ? available : size;
      if (dataBytes > available) {
        throw new Error(
          `truncated WAV: header says ${dataBytes} bytes of audio, file has ${available}`,
        );
      }
      return {
        ...format,
        frames: Math.floor(dataBytes / format.blockAlignBytes),
        dataOffsetBytes: body,
        dataBytes,
      };
    }
    // Chunks are padded to an even size.
    offset = body + size + (size & 1);
  }
  if (offset + 8 <= total && view.byteLength < total) {
    throw new Error(
      `not a WAV file: no audio (data chunk) in the first ${view.byteLength} bytes; ` +
        'read more of the file',
    );
  }
  throw new Error(format ? 'not a WAV file: no data chunk' : 'not a WAV file: no fmt chunk');
}

/** Decodes a whole WAV file into one Float32Array per channel (full-scale units). */
export function readWav(bytes: Uint8Array | ArrayBuffer): WavAudio {
  const info = parseWavHeader(bytes);
  const view = asView(bytes);
  const { channels, frames, blockAlignBytes, bitsPerSample, encoding } = info;
  const data: Float32Array[] = [];
  for (let c = 0; c < channels; c++) data.push(new Float32Array(frames));
  const bytesPerSample = bitsPerSample / 8;
  const read = sampleReader(view, encoding, bitsPerSample);
  let frameOffset = info.dataOffsetBytes;
  for (let i = 0; i < frames; i++) {
    let at = frameOffset;
    for (let c = 0; c < channels; c++) {
      // data[c] exists for every c < channels; the assertion only satisfies the index check.
      (data[c] as Float32Array)[i] = read(at);
      at += bytesPerSample;
    }
    frameOffset += blockAlignBytes;
  }
  return { ...info, data };
}

function sampleReader(
  view: DataView,
  encoding: WavEncoding,
  bitsPerSample: number,
): (offset: number) => number {
  if (encoding === 'float') {
    return bitsPerSample === 32 ? (o) => view.getFloat32(o, true) : (o) => view.getFloat64(o, true);
  }
  switch (bitsPerSample) {
    case 8:
      return (o) => (view.getUint8(o) - 128) / 128;
    case 16:
      return (o) => view.getInt16(o, true) / 32768;
    case 24:
      return (o) => {
        const u = view.getUint8(o) | (view.getUint8(o + 1) << 8) | (view.getInt8(o + 2) << 16);
        return u / 8388608;
      };
    default:
      return (o) => view.getInt32(o, true) / 2147483648;
  }
}
