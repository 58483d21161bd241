/**
 * The Demultiplexer with its analysis handed out (issue 9, item 7), as the capture worklet runs
 * it: each full window goes out as a request, through a structured clone with its buffers
 * transferred (what a MessagePort does), and the answer comes back some render quanta later.
 * Meanwhile the audio keeps coming; no process() call may do more than its bounded share, and
 * the frames must be exactly those of the analysis done in place.
 */
import { readFileSync } from 'node:fs';
import { describe, expect, it } from 'vitest';
import { answerAnalysis, type AnalysisReply, type AnalysisRequest } from './analysisHandoff';
import { boardSignal } from './boardModel';
import { DEFAULT_BOARD } from './boardProfile';
import {
  Demultiplexer,
  FRAME_FLAGS,
  FRAME_STRIDE,
  FRAME_T,
  FRAME_VALUES,
  type DemuxOptions,
} from './demux';
import { FLAGS } from './signal';
import { readWav } from './wav';

const QUANTUM = 128;
const FIXTURES = new URL('../../../fixtures/', import.meta.url);

function fixture(name: string): { left: Float32Array; right: Float32Array; fs: number } {
  const wav = readWav(new Uint8Array(readFileSync(new URL(`${name}/recording.wav`, FIXTURES))));
  const [left, right] = wav.data as [Float32Array, Float32Array];
  return { left, right, fs: wav.sampleRateHz };
}

interface Run {
  frames: number[];
  states: string[]; // consecutive repeats dropped
  requests: number;
  mostPerCall: number; // the most samples one process() call took off the backlog, beyond its own
  doneAfterFlush: boolean; // done at once on flush() (before any answer still out)
  gaps: number;
}

// The model's poses are held still and its sensors have no noise of their own: only the board's
// profile can tell their start edge (as for a still recording), so it is given (demux.test.ts).

/**
 * Feed 128-sample quanta; with `delayQuanta` the requests are answered that many quanta later
 * (Infinity: never, until flush), each one through structuredClone as a MessagePort would.
 */
function run(
  left: Float32Array,
  right: Float32Array,
  fs: number,
  options: DemuxOptions,
  delayQuanta: number | null,
): Run {
  const pending: { due: number; request: AnalysisRequest }[] = [];
  let quantum = 0;
  let requests = 0;
  const handOff =
    delayQuanta === null
      ? undefined
      : (request: AnalysisRequest, transfer: ArrayBuffer[]) => {
          requests++;
          const copy = structuredClone(request, { transfer });
          expect(request.left.length).toBe(0); // transferred, not copied
          pending.push({ due: quantum + delayQuanta, request: copy });
        };
  const answer = (p: { request: AnalysisRequest }): void => {
    const reply: AnalysisReply = answerAnalysis(p.request);
    demux.acceptAnalysis(
      structuredClone(reply, { transfer: [reply.left.buffer, reply.right.buffer] }),
    );
  };
  const demux = new Demultiplexer(fs, { ...options, maxFramesBuffered: 1 << 16, handOff });
  const out = new Float64Array(64 * FRAME_STRIDE);
  const frames: number[] = [];
  const states: string[] = [];
  const drain = (): void => {
    for (let n = demux.readFrames(out, 64); n > 0; n = demux.readFrames(out, 64)) {
      for (let i = 0; i < n * FRAME_STRIDE; i++) frames.push(out[i] as number);
    }
  };
  let mostPerCall = 0;
  for (let i = 0; i < left.length; i += QUANTUM, quantum++) {
    while (pending.length && (pending[0]?.due ?? Infinity) <= quantum) answer(pending.shift()!);
    const before = demux.behind;
    const l = left.subarray(i, i + QUANTUM);
    demux.process(l, right.subarray(i, i + QUANTUM));
    mostPerCall = Math.max(mostPerCall, before - demux.behind);
    drain();
    const s = demux.status.state;
    if (states[states.length - 1] !== s) states.push(s);
  }
  demux.flush();
  const doneAfterFlush = demux.done;
  while (pending.length) answer(pending.shift()!);
  expect(demux.done).toBe(true);
  drain();
  return { frames, states, requests, mostPerCall, doneAfterFlush, gaps: demux.status.gaps };
}

describe('Demultiplexer with its analysis handed out', () => {
  it.each([
    ['faults_laptop_44k', 300, true],
    // still: its windows are pooled until the take's end, so the answer comes on flush
    ['static_lowrate_8k', 40, false],
    ['static_usb_48k', 300, true],
  ])(
    'gives exactly the frames of the analysis done in place (%s, answered %i quanta later)',
    (name, delay, live) => {
      const { left, right, fs } = fixture(name);
      const options = { analysisSeconds: 2, catchUpSamples: 16 * QUANTUM };
      const inline = run(left, right, fs, options, null);
      const handed = run(left, right, fs, options, delay);
      // a still window cannot tell the start edge: the next is handed out, its evidence pooled
      expect(handed.requests).toBeGreaterThanOrEqual(1);
      expect(inline.frames.length / FRAME_STRIDE).toBeGreaterThan(100);
      expect(handed.frames).toEqual(inline.frames);
      // the backlog (2 s of window and the wait) is caught up 16 quanta per call, never more
      if (live) expect(handed.mostPerCall).toBe(16 * QUANTUM);
      else expect(handed.mostPerCall).toBeLessThanOrEqual(16 * QUANTUM);
      expect(handed.doneAfterFlush).toBe(live);
    },
  );

  it('hands out the next window when one says no, as the batch decoder tries the next stretch', () => {
    const fs = 22050;
    const board = boardSignal({ sampleRateHz: fs, durationS: 5, silence: { fromS: 0, toS: 1.6 } });
    const options = { analysisSeconds: 1, board: DEFAULT_BOARD };
    const inline = run(board.left, board.right, fs, options, null);
    const handed = run(board.left, board.right, fs, options, 200);
    expect(handed.requests).toBe(2);
    expect(handed.frames).toEqual(inline.frames);
    // while the stream catches up with the live input it says it is still listening
    expect(handed.states).toEqual(['analysing', 'no-signal', 'analysing', 'locked']);
  });

  it('decodes a take that stops while its only window is out, once the answer comes', () => {
    const fs = 48000;
    const board = boardSignal({ sampleRateHz: fs, durationS: 1.5 });
    const options = { analysisSeconds: 12, board: DEFAULT_BOARD };
    const inline = run(board.left, board.right, fs, options, null);
    const handed = run(board.left, board.right, fs, options, Infinity);
    expect(handed.requests).toBe(1);
    expect(handed.doneAfterFlush).toBe(false);
    expect(handed.frames.length / FRAME_STRIDE).toBeGreaterThan(1.5 * board.cycleHz - 4);
    expect(handed.frames).toEqual(inline.frames);
  });

  it('starts after the lost input, re-locking, when the answer outlasts its backlog', () => {
    const fs = 22050;
    const board = boardSignal({ sampleRateHz: fs, durationS: 8 });
    const options = { analysisSeconds: 1, backlogSeconds: 2, board: DEFAULT_BOARD };
    const inline = run(board.left, board.right, fs, options, null);
    // answered 4 s after the window filled: the ring holds the 1 s window and 2 s more
    const handed = run(board.left, board.right, fs, options, Math.round((4 * fs) / QUANTUM));
    const t = (frames: number[], f: number) => frames[f * FRAME_STRIDE + FRAME_T] as number;
    const first = t(handed.frames, 0);
    // the ring then holds 3 s (window + backlog) ending 5 s in: the stream starts about 2 s in
    expect(first).toBeGreaterThan(2.0);
    // its first cycle starts within one, and has nothing to anchor on: the next is a frame
    expect(first).toBeLessThan(2.0 + 3 / board.cycleHz + 0.02);
    // a second-order coupling anchors its first frame on a line: it says it is re-locking
    expect(handed.frames[FRAME_FLAGS]).toBe(FLAGS.notLocked);
    // every frame it makes is the in-place decoder's frame at that time
    const count = handed.frames.length / FRAME_STRIDE;
    const offset = inline.frames.length / FRAME_STRIDE - count;
    expect(offset).toBeGreaterThan(0);
    let worst = 0;
    for (let f = 0; f < count; f++) {
      expect(Math.abs(t(handed.frames, f) - t(inline.frames, f + offset))).toBeLessThan(1e-9);
      for (let k = FRAME_VALUES; k < FRAME_STRIDE; k++) {
        const a = handed.frames[f * FRAME_STRIDE + k] as number;
        worst = Math.max(
          worst,
          Math.abs(a - (inline.frames[(f + offset) * FRAME_STRIDE + k] as number)),
        );
      }
    }
    // the levels too, but for the integrators' constants, which the re-anchoring takes out
    expect(worst).toBeLessThan(1e-5);
    expect(handed.gaps).toBe(0);
  });
});
