import { describe, expect, it } from 'vitest';
import {
  checkRecordingFile,
  checkRecordingHeader,
  formatBytes,
  formatDuration,
  HEADER_PROBE_BYTES,
} from './fileCheck';
import { wavHeader, WAV_HEADER_BYTES } from './wavStream';

function withDataSize(bytes: number): Uint8Array {
  return wavHeader(22050, bytes);
}

describe('the Upload page header check', () => {
  it('accepts a stereo WAV and says what it is', () => {
    const v = checkRecordingHeader(
      withDataSize(22050 * 4 * 90),
      WAV_HEADER_BYTES + 22050 * 4 * 90,
      'take1.wav',
    );
    expect(v).toEqual({ ok: true, message: '22050 Hz, 16-bit pcm, 1 min 30 s' });
  });

  it('refuses a mono WAV before uploading it', () => {
    const head = wavHeader(44100, 1000);
    const view = new DataView(head.buffer);
    view.setUint16(22, 1, true); // channels
    view.setUint16(32, 2, true); // block align
    view.setUint32(28, 88200, true);
    const v = checkRecordingHeader(head, WAV_HEADER_BYTES + 1000, 'mono.wav');
    expect(v.ok).toBe(false);
    expect(v.message).toBe(
      'mono.wav has 1 channel(s): the board needs a stereo WAV (left: the multiplexer, right: the sync); record in stereo',
    );
  });

  it('refuses what is not a WAV, and an empty file', () => {
    const mp3 = new TextEncoder().encode('ID3\u0004\u0000 lots of mp3');
    expect(checkRecordingHeader(mp3, 5000, 'song.mp3')).toEqual({
      ok: false,
      message: 'song.mp3 is not a WAV file: upload the WAV exactly as the recorder wrote it',
    });
    expect(checkRecordingHeader(new Uint8Array(0), 0, 'x.wav').message).toBe('x.wav is empty');
  });

  it('lets a recorder that lost power through: the server repairs the sizes', () => {
    const v = checkRecordingHeader(withDataSize(1_000_000), WAV_HEADER_BYTES + 4000, 'cut.wav');
    expect(v.ok).toBe(true);
    expect(v.message).toMatch(/more audio than the file holds/);
  });

  it('formats sizes and durations', () => {
    expect(formatBytes(600 * 1024 * 1024)).toBe('600.0 MB');
    expect(formatDuration(3725)).toBe('1 h 02 min');
    expect(formatDuration(8.04)).toBe('8.0 s');
  });
});

describe('checkRecordingFile (the Upload page and the Takes panel)', () => {
  it('reads only the header of a file and judges it as checkRecordingHeader does', async () => {
    const seconds = 30;
    const pcm = 22050 * 4 * seconds;
    const body = new Uint8Array(WAV_HEADER_BYTES + pcm);
    body.set(withDataSize(pcm));
    const file = new File([body], 'take.wav', { type: 'audio/wav' });
    let asked: [number | undefined, number | undefined] | null = null;
    const probe = {
      name: file.name,
      size: file.size,
      slice: (start?: number, end?: number) => {
        asked = [start, end];
        return file.slice(start, end);
      },
    };
    expect(await checkRecordingFile(probe)).toEqual({
      ok: true,
      message: '22050 Hz, 16-bit pcm, 30.0 s',
    });
    expect(asked).toEqual([0, HEADER_PROBE_BYTES]); // 64 kB of a 2.6 MB file, not all of it
  });

  it('refuses a text file by its name, as both pages say it', async () => {
    const file = new File(['not audio at all'], 'notes.txt');
    expect(await checkRecordingFile(file)).toEqual({
      ok: false,
      message: 'notes.txt is not a WAV file: upload the WAV exactly as the recorder wrote it',
    });
  });
});
