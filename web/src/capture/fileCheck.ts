/**
 * The Upload page's first look at a file (issue 5, item 5): read its header locally so a mono
 * or non-WAV file is refused in a second, not after an hour's upload. The server checks again.
 */
import { parseWavHeader } from '../dsp/wav';

export const HEADER_PROBE_BYTES = 64 * 1024;

export interface FileVerdict {
  ok: boolean;
  message: string; // what is wrong, or a one-line summary of the recording
}

/** Judge a file from its first bytes and its size. */
export function checkRecordingHeader(
  head: Uint8Array,
  fileBytes: number,
  fileName: string,
): FileVerdict {
  if (fileBytes === 0) return { ok: false, message: `${fileName} is empty` };
  const magic = String.fromCharCode(...head.subarray(0, 4));
  if (magic !== 'RIFF' && magic !== 'RF64') {
    return {
      ok: false,
      message: `${fileName} is not a WAV file: upload the WAV exactly as the recorder wrote it`,
    };
  }
  let info;
  try {
    info = parseWavHeader(head, fileBytes);
  } catch (error) {
    const why = (error as Error).message;
    // What the server can still use: a recorder that lost power (sizes past the end, which
    // the server repairs), encodings it reads and this check does not, a very long header.
    if (why.startsWith('truncated WAV')) {
      return {
        ok: true,
        message: 'the header says more audio than the file holds: the server keeps what is there',
      };
    }
    if (why.startsWith('unsupported WAV encoding') || why.includes('read more of the file')) {
      return { ok: true, message: `not checked here (${why}): the server will check it` };
    }
    return { ok: false, message: `${fileName}: ${why}` };
  }
  if (info.channels !== 2) {
    return {
      ok: false,
      message:
        `${fileName} has ${info.channels} channel(s): the board needs a stereo WAV ` +
        '(left: the multiplexer, right: the sync); record in stereo',
    };
  }
  const seconds = info.frames / info.sampleRateHz;
  return {
    ok: true,
    message: `${info.sampleRateHz} Hz, ${info.bitsPerSample}-bit ${info.encoding}, ${formatDuration(seconds)}`,
  };
}

/** The check both upload places make (the Upload page, a session's Takes panel): the file's
 * first HEADER_PROBE_BYTES read locally and judged, before a byte is sent. */
export async function checkRecordingFile(
  file: Pick<File, 'name' | 'size' | 'slice'>,
): Promise<FileVerdict> {
  const head = new Uint8Array(await file.slice(0, HEADER_PROBE_BYTES).arrayBuffer());
  return checkRecordingHeader(head, file.size, file.name);
}

export function formatDuration(seconds: number): string {
  if (!Number.isFinite(seconds)) return '?';
  const s = Math.round(seconds);
  const m = Math.floor(s / 60);
  const h = Math.floor(m / 60);
  if (h > 0) return `${h} h ${String(m % 60).padStart(2, '0')} min`;
  if (m > 0) return `${m} min ${String(s % 60).padStart(2, '0')} s`;
  return `${seconds.toFixed(1)} s`;
}

export function formatBytes(bytes: number): string {
  if (bytes < 1024) return `${bytes} B`;
  if (bytes < 1024 ** 2) return `${(bytes / 1024).toFixed(0)} kB`;
  if (bytes < 1024 ** 3) return `${(bytes / 1024 ** 2).toFixed(1)} MB`;
  return `${(bytes / 1024 ** 3).toFixed(2)} GB`;
}
