/**
 * The TypeScript side of the cross-language test vectors (shared/vectors/README.md): kind ->
 * adapter that runs our implementation on a vector's input and returns its output, to be
 * compared with the vector's `expected`. The Python twin is KINDS in tests/python/test_vectors.py.
 *
 * To add a kind, add one line to VECTOR_KINDS (and, if the input needs unpacking, a small adapter
 * above it). Vectors of a kind that is not here are reported as skipped by src/vectors.test.ts.
 */
import type { BoardProfile } from './dsp/boardProfile';
import { Demultiplexer, FRAME_FLAGS, FRAME_STRIDE, FRAME_T, FRAME_VALUES } from './dsp/demux';
import { DATA_SLOTS } from './dsp/signal';
import { readWav } from './dsp/wav';
import { inclinationDegBatch } from './mocap/inclination';
import { MOCAP_VECTOR_KINDS } from './mocap/vectorAdapters';
import { SESSION_VECTOR_KINDS } from './session/vectorAdapters';
import { pointsOnSourceClock } from './ui/retimeDtw';

/** What an adapter may ask of the runner; keeps adapters free of node:fs. */
export interface VectorContext {
  /** The bytes of a file named relative to shared/vectors. */
  readFile(relativePath: string): Uint8Array;
}

export type VectorInput = Readonly<Record<string, unknown>>;
export type VectorAdapter = (input: VectorInput, context: VectorContext) => Record<string, unknown>;

/** input[key] as a flat Float64Array of rows of `width` numbers ([[x, y, z], ...]). */
export function numberRows(input: VectorInput, key: string, width: number): Float64Array {
  const rows = input[key];
  if (!Array.isArray(rows)) throw new Error(`vector input "${key}" is not a list of rows`);
  const out = new Float64Array(rows.length * width);
  rows.forEach((row: unknown, i) => {
    if (!Array.isArray(row) || row.length !== width || !row.every((v) => typeof v === 'number')) {
      throw new Error(`vector input "${key}"[${i}] is not ${width} numbers`);
    }
    out.set(row as number[], i * width);
  });
  return out;
}

function inputString(input: VectorInput, key: string): string {
  const value = input[key];
  if (typeof value !== 'string') throw new Error(`vector input "${key}" is not a string`);
  return value;
}

const inclinationVector: VectorAdapter = (input) => {
  const a = numberRows(input, 'a', 3);
  return { inclination_deg: inclinationDegBatch(a, new Float64Array(a.length / 3)) };
};

const wavReadVector: VectorAdapter = (input, context) => {
  const wav = readWav(context.readFile(inputString(input, 'file')));
  return {
    sample_rate_hz: wav.sampleRateHz,
    channels: wav.channels,
    frames: wav.frames,
    data: wav.data,
  };
};

/** Samples per process() call when a vector's recording is fed to the demultiplexer. */
const DEMUX_CHUNK = 1000;

/** The whole recording through a Demultiplexer in chunks, then flush (like decode_file). */
const demuxDecodeVector: VectorAdapter = (input, context) => {
  const wav = readWav(context.readFile(inputString(input, 'file')));
  const [left, right] = wav.data;
  if (!left || !right) throw new Error('demux.decode needs a stereo recording');
  const board = input['board'] ? (input['board'] as BoardProfile) : null;
  const demux = new Demultiplexer(wav.sampleRateHz, { board });
  for (let i = 0; i < wav.frames; i += DEMUX_CHUNK) {
    demux.process(left.subarray(i, i + DEMUX_CHUNK), right.subarray(i, i + DEMUX_CHUNK));
  }
  demux.flush();
  const status = demux.status;
  if (status.state === 'uncertain') return { frames: 0, refused: true };
  const buffer = new Float64Array(status.frames * FRAME_STRIDE);
  const n = demux.readFrames(buffer, status.frames);
  const t_s: number[] = [];
  const flags: number[] = [];
  const values: number[][] = [];
  for (let f = 0; f < n; f++) {
    const frame = buffer.subarray(f * FRAME_STRIDE, (f + 1) * FRAME_STRIDE);
    t_s.push(frame[FRAME_T] as number);
    flags.push(frame[FRAME_FLAGS] as number);
    values.push(Array.from(frame.subarray(FRAME_VALUES, FRAME_VALUES + DATA_SLOTS)));
  }
  return {
    frames: n,
    refused: false,
    start_edge: status.startEdge,
    data_polarity_from: status.dataPolarityFrom,
    t_s,
    values,
    flags,
    swapped_channels: status.swappedChannels,
    sync_polarity: status.syncPolarity,
    data_polarity: status.dataPolarity,
    coupling_order: status.coupling?.order ?? null,
    ringing_corrected: status.ringingCorrected,
    gaps: status.gaps,
  };
};

/** The page's dtw: the clip's points low-passed on its own clock under the span's pace. */
const sourceClockVector: VectorAdapter = (input) => {
  const K = input['K'] as number;
  const points = numberRows(input, 'points', 3 * K);
  const out = pointsOnSourceClock(points, K, input['fps'] as number, input['pace'] as number);
  const flat = out ?? points;
  const rows: number[][] = [];
  for (let f = 0; f < flat.length / (3 * K); f++) {
    rows.push(Array.from(flat.subarray(3 * K * f, 3 * K * (f + 1))));
  }
  return { smoothed: out !== null, points: rows };
};

/** kind -> adapter. One line per kind. */
export const VECTOR_KINDS: Readonly<Record<string, VectorAdapter>> = {
  'mocap.inclination_deg': inclinationVector,
  'wav.read': wavReadVector,
  'demux.decode': demuxDecodeVector,
  ...MOCAP_VECTOR_KINDS,
  ...SESSION_VECTOR_KINDS,
  'retime.source_clock': sourceClockVector,
};
