/**
 * The live demultiplexer as the capture page meets it: any block size, any sample rate the
 * field has, silence before the signal, a cable pulled mid-take, a mono cable. The shared vectors
 * (frames equal to the Python decoder's) are in demux.vectors.test.ts.
 */
import { readFileSync } from 'node:fs';
import { DEFAULT_BOARD, type BoardProfile } from './boardProfile';
import { describe, expect, it } from 'vitest';
import { boardSignal, type BoardSignal } from './boardModel';
import {
  Demultiplexer,
  FRAME_FLAGS,
  FRAME_STRIDE,
  FRAME_T,
  FRAME_VALUES,
  type DemuxStatus,
} from './demux';
import { MESSAGES } from './errors';
import { DATA_SLOTS, FLAGS } from './signal';
import { readWav } from './wav';

const FIXTURES = new URL('../../../fixtures/', import.meta.url);

interface Decoded {
  frames: Float64Array; // FRAME_STRIDE numbers per frame
  count: number;
  states: DemuxStatus['state'][]; // the status after every block, consecutive repeats dropped
  status: DemuxStatus;
}

function decode(
  left: Float32Array,
  right: Float32Array,
  fs: number,
  block: number,
  options: { analysisSeconds?: number; lowLatency?: boolean; board?: BoardProfile | null } = {},
  flush = true,
): Decoded {
  // the model's poses are held still and its sensors have no noise of their own: only the
  // board's profile can tell its start edge (as for a still recording), so it is given
  const demux = new Demultiplexer(fs, {
    board: DEFAULT_BOARD,
    ...options,
    maxFramesBuffered: 1 << 16,
  });
  const states: DemuxStatus['state'][] = [];
  const frames: number[] = [];
  const out = new Float64Array(64 * FRAME_STRIDE);
  const drain = (): void => {
    for (let n = demux.readFrames(out, 64); n > 0; n = demux.readFrames(out, 64)) {
      for (let i = 0; i < n * FRAME_STRIDE; i++) frames.push(out[i] as number);
    }
  };
  for (let i = 0; i < left.length; i += block) {
    demux.process(left.subarray(i, i + block), right.subarray(i, i + block));
    drain();
    const s = demux.status.state;
    if (states[states.length - 1] !== s) states.push(s);
  }
  if (flush) demux.flush();
  drain();
  return {
    frames: Float64Array.from(frames),
    count: frames.length / FRAME_STRIDE,
    states,
    status: demux.status,
  };
}

function fixture(name: string): { left: Float32Array; right: Float32Array; fs: number } {
  const wav = readWav(new Uint8Array(readFileSync(new URL(`${name}/recording.wav`, FIXTURES))));
  const [left, right] = wav.data as [Float32Array, Float32Array];
  return { left, right, fs: wav.sampleRateHz };
}

function vectorRecording(name: string): { left: Float32Array; right: Float32Array; fs: number } {
  const url = new URL(`../../../shared/vectors/${name}.wav`, import.meta.url);
  const wav = readWav(new Uint8Array(readFileSync(url)));
  const [left, right] = wav.data as [Float32Array, Float32Array];
  return { left, right, fs: wav.sampleRateHz };
}

/** Largest |value - expected| over the frames (full scale). */
function worstError(d: Decoded, board: BoardSignal): { worst: number; mean: number } {
  let worst = 0;
  let sum = 0;
  for (let f = 0; f < d.count; f++) {
    for (let k = 0; k < DATA_SLOTS; k++) {
      const e = Math.abs(
        (d.frames[f * FRAME_STRIDE + FRAME_VALUES + k] as number) - (board.expected[k] as number),
      );
      worst = Math.max(worst, e);
      sum += e;
    }
  }
  return { worst, mean: sum / (d.count * DATA_SLOTS) };
}

describe('Demultiplexer', () => {
  it.each([
    ['faults_laptop_44k', 'drops, repeats, a pulled cable, swapped and inverted channels', 3],
    ['static_lowrate_8k', '8 kHz with the ringing correction', 0],
    ['static_usb_48k', 'second-order coupling at 48 kHz', 0],
  ])(
    'gives exactly the same frames fed 128 or 10 000 samples at a time (%s: %s)',
    (name, _what, minGaps) => {
      const { left, right, fs } = fixture(name);
      const small = decode(left, right, fs, 128);
      const large = decode(left, right, fs, 10_000);
      expect(small.count).toBeGreaterThan(100);
      expect(small.status.gaps).toBeGreaterThanOrEqual(minGaps);
      if (fs === 8000) expect(small.status.ringingCorrected).toBe(true);
      if (name.startsWith('faults')) expect(small.status.swappedChannels).toBe(true);
      expect(large.count).toBe(small.count);
      expect(Array.from(large.frames)).toEqual(Array.from(small.frames));
    },
  );

  it.each([
    'demux.decode/drop_and_silence_22k',
    'demux.decode/lowrate_8k_ringing',
    'demux.decode/swapped_inverted_32k',
    'faults_laptop_44k',
    'sweep_laptop_16k',
  ])('decides edges early (lowLatency) with the same frames as the batch rule: %s', (name) => {
    const { left, right, fs } = name.startsWith('demux.') ? vectorRecording(name) : fixture(name);
    const early = decode(left, right, fs, 128, { lowLatency: true });
    const batch = decode(left, right, fs, 128, { lowLatency: false });
    expect(early.count).toBeGreaterThan(80);
    expect(Array.from(early.frames)).toEqual(Array.from(batch.frames));
  });

  it.each([8000, 22050, 44100, 48000, 96000])(
    'decodes a board at %i Hz to its levels within 5e-4 full scale',
    (fs) => {
      const board = boardSignal({ sampleRateHz: fs, durationS: 3, cornerHz: 10, seed: fs });
      const d = decode(board.left, board.right, fs, 128, { analysisSeconds: 2 });
      const expectedFrames = 3 * board.cycleHz;
      expect(d.count).toBeGreaterThan(expectedFrames - 4);
      expect(d.count).toBeLessThanOrEqual(expectedFrames + 1);
      const { worst, mean } = worstError(d, board);
      expect(worst).toBeLessThan(5e-4);
      expect(mean).toBeLessThan(1e-4);
      expect(d.status.cycleHz).toBeCloseTo(board.cycleHz, 1);
      expect(d.status.coupling?.order).toBe(2);
      expect(d.status.coupling?.cornerHz).toBeCloseTo(10, 0);
    },
  );

  it('says no-signal over silence, then locks when the signal comes', () => {
    const fs = 22050;
    const board = boardSignal({ sampleRateHz: fs, durationS: 5, silence: { fromS: 0, toS: 1.6 } });
    const d = decode(board.left, board.right, fs, 128, { analysisSeconds: 1 });
    expect(d.states).toEqual(['analysing', 'no-signal', 'locked']);
    // the second window (1-2 s) holds 0.4 s of signal, enough cycles to lock on
    const first = d.frames[FRAME_T] as number;
    expect(first).toBeGreaterThanOrEqual(1.6);
    expect(first).toBeLessThan(1.6 + 3 / board.cycleHz);
    expect(d.status.frames).toBe(d.count);
  });

  it('flags the gap of a pulled cable and re-locks within 2 cycles', () => {
    const fs = 44100;
    const silence = { fromS: 2.0, toS: 2.3 };
    const board = boardSignal({ sampleRateHz: fs, durationS: 4, silence });
    const d = decode(board.left, board.right, fs, 128, { analysisSeconds: 1.5 });
    expect(d.status.gaps).toBe(1);
    const gapFrames: number[] = [];
    for (let f = 0; f < d.count; f++) {
      if ((d.frames[f * FRAME_STRIDE + FRAME_FLAGS] as number) & FLAGS.gapBefore) gapFrames.push(f);
    }
    expect(gapFrames.length).toBe(1);
    const g = gapFrames[0] as number;
    const before = d.frames[(g - 1) * FRAME_STRIDE + FRAME_T] as number;
    const after = d.frames[g * FRAME_STRIDE + FRAME_T] as number;
    expect(before).toBeLessThan(silence.fromS);
    expect(after).toBeGreaterThan(silence.toS);
    // the first cycle after the gap has nothing to anchor on; the second is a frame
    expect(after - silence.toS).toBeLessThan(2 / board.cycleHz + 2 / fs);
    expect(d.states).toContain('no-signal');
    expect(d.states[d.states.length - 1]).toBe('locked');
    // and its levels are right again straight away
    const { worst } = worstError(
      { ...d, frames: d.frames.subarray(g * FRAME_STRIDE), count: d.count - g },
      board,
    );
    expect(worst).toBeLessThan(1e-3);
  });

  it('streams without allocating per block: under 256 bytes of heap per 128-sample quantum', () => {
    const fs = 48000;
    const board = boardSignal({ sampleRateHz: fs, durationS: 24 });
    const demux = new Demultiplexer(fs, {
      analysisSeconds: 2,
      maxFramesBuffered: 64,
      board: DEFAULT_BOARD,
    });
    const blocks: [Float32Array, Float32Array][] = [];
    for (let i = 0; i < board.left.length; i += 128) {
      blocks.push([board.left.subarray(i, i + 128), board.right.subarray(i, i + 128)]);
    }
    const out = new Float64Array(64 * FRAME_STRIDE);
    const feed = (from: number, to: number): void => {
      for (let k = from; k < to; k++) {
        const [l, r] = blocks[k] as [Float32Array, Float32Array];
        demux.process(l, r);
        demux.readFrames(out, 64);
      }
    };
    const half = blocks.length >> 1;
    feed(0, half); // the analysis and the JIT's warm-up allocate
    const before = process.memoryUsage().heapUsed;
    feed(half, blocks.length);
    const perQuantum = (process.memoryUsage().heapUsed - before) / (blocks.length - half);
    expect(demux.status.frames).toBeGreaterThan(20 * board.cycleHz);
    expect(perQuantum).toBeLessThan(256);
  });

  it("says no-sync, in the batch decoder's words, when both channels carry the same signal", () => {
    const fs = 44100;
    const board = boardSignal({ sampleRateHz: fs, durationS: 3 });
    const d = decode(board.left, board.left, fs, 128, { analysisSeconds: 1 }, false);
    expect(d.count).toBe(0);
    expect(d.status.state).toBe('no-sync');
    expect(d.status.message).toBe(MESSAGES.noSync);
  });

  it('says the left cable is out when only the sync arrives', () => {
    const fs = 22050;
    const board = boardSignal({ sampleRateHz: fs, durationS: 2 });
    const d = decode(new Float32Array(board.left.length), board.right, fs, 128, {
      analysisSeconds: 1,
    });
    expect(d.count).toBe(0);
    expect(d.status.state).toBe('no-signal');
    expect(d.status.message).toBe(MESSAGES.noData);
  });

  it('says "move a limb to lock" for a still recording without a board profile, and keeps asking', () => {
    const fs = 48000;
    const board = boardSignal({ sampleRateHz: fs, durationS: 3 });
    const d = decode(board.left, board.right, fs, 128, { analysisSeconds: 1, board: null });
    expect(d.count).toBe(0);
    expect(d.status.state).toBe('uncertain');
    expect(d.status.message).toBe(MESSAGES.stillStart);
  });

  it("decodes a still board with its reference at the sensors' zero g and 3 dB more on the left, given its profile", () => {
    const fs = 44100;
    const profile: BoardProfile = { ...DEFAULT_BOARD, name: 'mid', reference_volts: 1.65 };
    const board = boardSignal({ sampleRateHz: fs, durationS: 3, board: profile, imbalanceDb: 3 });
    const d = decode(board.left, board.right, fs, 128, { analysisSeconds: 2, board: profile });
    expect(d.status.startEdge).toBe('board profile');
    // the reference at zero g cannot tell the data polarity: the sync's is taken
    expect(d.status.dataPolarityFrom).toBe('sync polarity');
    expect(d.count).toBeGreaterThan(2 * board.cycleHz);
    const { worst } = worstError(d, board);
    expect(worst).toBeLessThan(5e-4);
  });

  it('decodes a recording shorter than its analysis window on flush', () => {
    const fs = 48000;
    const board = boardSignal({ sampleRateHz: fs, durationS: 1.5 });
    const d = decode(board.left, board.right, fs, 128, { analysisSeconds: 12 }, false);
    expect(d.count).toBe(0);
    expect(d.status.state).toBe('analysing');
    const flushed = decode(board.left, board.right, fs, 128, { analysisSeconds: 12 });
    expect(flushed.count).toBeGreaterThan(1.5 * board.cycleHz - 4);
    expect(flushed.status.state).toBe('locked');
    expect(flushed.status.message).toMatch(/^Locked · 59\.3 Hz · 48 kHz · 2 channels$/);
  });

  it.each([
    [true, 'within one render quantum'],
    [false, 'within 1/8 cycle and a quantum (the batch rule)'],
  ])(
    'at 48 kHz, lowLatency %s, has every frame readable %s of the end of its cycle',
    (lowLatency) => {
      const fs = 48000;
      const board = boardSignal({ sampleRateHz: fs, durationS: 3 });
      const demux = new Demultiplexer(fs, { analysisSeconds: 1, lowLatency, board: DEFAULT_BOARD });
      const out = new Float64Array(16 * FRAME_STRIDE);
      let worstLatency = 0;
      let seen = 0;
      for (let i = 0; i < board.left.length; i += 128) {
        demux.process(board.left.subarray(i, i + 128), board.right.subarray(i, i + 128));
        const fed = Math.min(i + 128, board.left.length);
        const n = demux.readFrames(out, 16);
        for (let f = 0; f < n; f++) {
          const fall = (out[f * FRAME_STRIDE + FRAME_T] as number) * fs;
          const end = fall + fs / board.cycleHz;
          if (fed > 1.1 * fs) worstLatency = Math.max(worstLatency, fed - end); // after the analysis
          seen++;
        }
      }
      expect(seen).toBeGreaterThan(150);
      // the edge ending the cycle is measured 9 samples after it (lowLatency), or certain 1/8 cycle
      // after it (the batch rule: no rival within minSep); then the frame waits for the quantum's end
      const decided = lowLatency ? 12 : fs / board.cycleHz / 8 + 2;
      expect(worstLatency).toBeLessThan(decided + 128);
    },
  );
});
