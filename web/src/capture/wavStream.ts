/**
 * The live take as a streaming WAV (issue 5, item 4): a 44-byte stereo 16-bit PCM header whose
 * size fields say "unknown" (0xFFFFFFFF, what streaming recorders write), then interleaved PCM.
 * The server repairs the sizes when the upload is finished (api/audio_check.py,
 * repair_wav_sizes), so the header never has to be rewritten: tus only ever appends.
 */

export const WAV_HEADER_BYTES = 44;
export const PCM_BITS = 16;
export const CHANNELS = 2; // left: the multiplexer, right: the sync (DESIGN.md section 1)
export const BLOCK_ALIGN_BYTES = (CHANNELS * PCM_BITS) / 8; // bytes of one stereo sample frame
/** A streaming WAV's size fields before it is finished. */
export const SIZE_UNKNOWN = 0xffffffff;

/** The canonical 44-byte RIFF/WAVE header for 16-bit stereo PCM at `sampleRateHz`. */
export function wavHeader(sampleRateHz: number, dataBytes: number = SIZE_UNKNOWN): Uint8Array {
  if (!Number.isInteger(sampleRateHz) || sampleRateHz <= 0) {
    throw new Error(`a WAV needs a whole, positive sample rate, not ${sampleRateHz} Hz`);
  }
  const bytes = new Uint8Array(WAV_HEADER_BYTES);
  const view = new DataView(bytes.buffer);
  const ascii = (offset: number, text: string) => {
    for (let i = 0; i < text.length; i++) bytes[offset + i] = text.charCodeAt(i);
  };
  const riffBytes = dataBytes === SIZE_UNKNOWN ? SIZE_UNKNOWN : dataBytes + WAV_HEADER_BYTES - 8;
  ascii(0, 'RIFF');
  view.setUint32(4, riffBytes, true);
  ascii(8, 'WAVE');
  ascii(12, 'fmt ');
  view.setUint32(16, 16, true); // fmt chunk size
  view.setUint16(20, 1, true); // WAVE_FORMAT_PCM
  view.setUint16(22, CHANNELS, true);
  view.setUint32(24, sampleRateHz, true);
  view.setUint32(28, sampleRateHz * BLOCK_ALIGN_BYTES, true); // bytes per second
  view.setUint16(32, BLOCK_ALIGN_BYTES, true);
  view.setUint16(34, PCM_BITS, true);
  ascii(36, 'data');
  view.setUint32(40, dataBytes, true);
  return bytes;
}

/**
 * Interleave two full-scale float channels into 16-bit PCM at `out[offset...]` (as many
 * sample frames as `left` holds), clipping to the 16-bit range; returns the next offset.
 */
export function interleaveInt16(
  left: Float32Array,
  right: Float32Array,
  out: Int16Array,
  offset: number,
): number {
  let o = offset;
  for (let i = 0; i < left.length; i++) {
    out[o++] = toInt16(left[i] ?? 0);
    out[o++] = toInt16(right[i] ?? 0);
  }
  return o;
}

function toInt16(x: number): number {
  const scaled = Math.round(x * 32768);
  return scaled > 32767 ? 32767 : scaled < -32768 ? -32768 : scaled;
}

/**
 * The tus chunk for `seconds` of audio: a whole number of sample frames, so a resumed or
 * abandoned upload always ends on a frame boundary.
 */
export function chunkBytesFor(sampleRateHz: number, seconds: number): number {
  const frames = Math.max(1, Math.round(sampleRateHz * seconds));
  return frames * BLOCK_ALIGN_BYTES;
}

/** Seconds of audio in `bytes` of the streaming WAV (header included). */
export function secondsInWav(bytes: number, sampleRateHz: number): number {
  const pcm = Math.max(0, bytes - WAV_HEADER_BYTES);
  return Math.floor(pcm / BLOCK_ALIGN_BYTES) / sampleRateHz;
}
