/**
 * The Demultiplexer as a line-oriented process, for the Python property tests that hold the twins
 * to one answer on takes they draw at random (server/tests/decode/test_any_board.py): reads one
 * request per line on stdin, `{"wav": PATH, "board": PROFILE | null}`, and answers one JSON line
 * on stdout: `{"refused": bool, "start_edge", "sync_polarity", "data_polarity", "t", "v"}`.
 *
 *   cd web && npx vite-node bench/decode-lines.ts
 */
import { readFileSync } from 'node:fs';
import { createInterface } from 'node:readline';
import type { BoardProfile } from '../src/dsp/boardProfile';
import { Demultiplexer, FRAME_STRIDE, FRAME_T, FRAME_VALUES } from '../src/dsp/demux';
import { DATA_SLOTS } from '../src/dsp/signal';
import { readWav } from '../src/dsp/wav';

function decode(path: string, board: BoardProfile | null): Record<string, unknown> {
  const wav = readWav(new Uint8Array(readFileSync(path)));
  const [left, right] = wav.data as [Float32Array, Float32Array];
  const demux = new Demultiplexer(wav.sampleRateHz, { maxFramesBuffered: 1 << 16, board });
  for (let i = 0; i < left.length; i += 128) {
    demux.process(left.subarray(i, i + 128), right.subarray(i, i + 128));
  }
  demux.flush();
  const status = demux.status;
  if (status.state === 'uncertain') return { refused: true, message: status.message };
  const frames = new Float64Array(status.frames * FRAME_STRIDE);
  const n = demux.readFrames(frames, status.frames);
  const t: number[] = [];
  const v: number[][] = [];
  for (let i = 0; i < n; i++) {
    const o = i * FRAME_STRIDE;
    t.push(frames[o + FRAME_T] as number);
    v.push(Array.from(frames.subarray(o + FRAME_VALUES, o + FRAME_VALUES + DATA_SLOTS)));
  }
  return {
    refused: false,
    state: status.state,
    start_edge: status.startEdge,
    sync_polarity: status.syncPolarity,
    data_polarity: status.dataPolarity,
    t,
    v,
  };
}

const lines = createInterface({ input: process.stdin });
lines.on('line', (line) => {
  if (!line.trim()) return;
  const request = JSON.parse(line) as { wav: string; board: BoardProfile | null };
  let answer: Record<string, unknown>;
  try {
    answer = decode(request.wav, request.board ?? null);
  } catch (err) {
    answer = { refused: false, error: String(err) };
  }
  process.stdout.write(JSON.stringify(answer) + '\n');
});
