/**
 * The live demultiplexer: two channels in, one frame per cycle out (DESIGN.md sections 1-2).
 * The batch twin is server/accmocap/decode/stream.py (CycleCutter and FrameAssembler); the
 * shared vectors (shared/vectors/demux.decode) hold the two to the same frames.
 *
 * 1. Analysis (analysis.ts) on the first window of audio (ANALYSIS_S, or what the caller asks
 *    for, or the whole input if it ends sooner): which channel is the sync, the polarities, the
 *    cycle rate, the coupling and the ringing. A window that says no (silence, no sync) is
 *    dropped and the next one tried, like the batch decoder's analyse_file.
 * 2. Streaming, sample by sample: the data channel through the inverse coupling into a ring, the
 *    sync into the edge detector (edges.ts), edges into cycles (cycles.ts), each cycle's settled
 *    slot windows averaged (slots.ts), the ringing unmixed where it matters (ringing.ts, with
 *    the next cycle as context), the cycle re-anchored on its neighbours' references
 *    (reanchor.ts), flagged, and written to the frame ring.
 *
 * Every buffer is allocated in the constructor or once after the analysis: process() allocates
 * nothing, so it can run on the audio thread.
 */
import { analyse, ANALYSIS_S, MIN_CYCLES, UncertainStartEdge, type Analysis } from './analysis';
import type { BoardProfile } from './boardProfile';
import { InverseCoupling } from './coupling';
import { CycleAssembler, slotBounds, type CycleSink } from './cycles';
import { EdgeDetector, WEAK_SWING_FS, type EdgeSink } from './edges';
import { DecodeError, MESSAGES } from './errors';
import { reanchor } from './reanchor';
import { REACH, RingingCorrector, type RingingRow } from './ringing';
import { CYCLE_HZ_TOLERANCE, DATA_SLOTS, FLAGS, NOMINAL_CYCLE_HZ, SLOTS_PER_CYCLE } from './signal';
import { slotLevels, slotWindows } from './slots';
import type { EdgeEvidence, StartEdgeEvidence } from './startEdge';
import { tuning } from './tuning';

export interface DemuxStatus {
  state:
    | 'waiting'
    | 'analysing'
    | 'uncertain' // the start edge cannot be told yet: nothing moved (move a limb to lock)
    | 'locked'
    | 'no-signal'
    | 'no-sync'
    | 'weak'
    | 'clipping';
  message: string; // one plain line for the person
  sampleRateHz: number;
  cycleHz: number | null;
  swappedChannels: boolean | null;
  syncPolarity: 'normal' | 'inverted' | null;
  dataPolarity: 'normal' | 'inverted' | null;
  dataPolarityFrom: 'sync polarity' | 'board profile' | null;
  startEdge: StartEdgeEvidence | null; // what told the start edge
  coupling: { order: number; cornerHz: number; q: number } | null;
  ringingCorrected: boolean;
  frames: number; // emitted so far
  gaps: number;
}

/** The status before any audio has been analysed. */
export function waitingStatus(sampleRateHz: number): DemuxStatus {
  return {
    state: 'waiting',
    message: 'waiting for audio',
    sampleRateHz,
    cycleHz: null,
    swappedChannels: null,
    syncPolarity: null,
    dataPolarity: null,
    dataPolarityFrom: null,
    startEdge: null,
    coupling: null,
    ringingCorrected: false,
    frames: 0,
    gaps: 0,
  };
}

/** Numbers per frame in the output: t_s, flags, then the 15 slot values (full scale). */
export const FRAME_STRIDE: number = 2 + DATA_SLOTS;
/** Offsets within a frame. */
export const FRAME_T = 0;
export const FRAME_FLAGS = 1;
export const FRAME_VALUES = 2;

/** |sample| at or above this counts as clipped (full scale 1.0). */
const CLIP_FS = tuning('frames', 'clip_fs');
/** Frames the output ring holds by default (about a minute at 60 Hz). */
const DEFAULT_FRAMES_BUFFERED = 4096;
/** Without a frame for this long the status says the sync was lost (seconds). */
const LOST_AFTER_S = 0.25;
/** No sample above this for LOST_AFTER_S is silence (-60 dBFS), not a lost sync. */
const SILENT_PEAK_FS = 1e-3;
/** Cycle rows kept: the one being finished, two before it (anchors) and one after (ringing). */
const ROWS = 4;

/** One cycle on its way to a frame. */
class Row implements RingingRow {
  fall = 0; // samples from the decode's start
  rise = 0;
  nextFall = 0;
  swingFs = 0;
  clipped = false;
  contiguous = false; // directly follows the row before it
  readonly bounds = new Float64Array(SLOTS_PER_CYCLE + 1); // samples
  readonly wa = new Float64Array(SLOTS_PER_CYCLE); // samples
  readonly wb = new Float64Array(SLOTS_PER_CYCLE); // samples
  readonly levels = new Float64Array(SLOTS_PER_CYCLE); // window averages, full scale
  readonly centers = new Float64Array(SLOTS_PER_CYCLE); // samples
  readonly unmixed = new Float64Array(SLOTS_PER_CYCLE); // full scale
  readonly leak = new Float64Array(SLOTS_PER_CYCLE * 2 * REACH); // ringing leak weights
  leakFinal = 0; // slots of `leak` that are final
}

/** The streaming half, built once the analysis is known. */
class Stream implements EdgeSink, CycleSink {
  private readonly inverse: InverseCoupling;
  private readonly x: Float64Array; // restored data, a ring
  private readonly clip: Uint8Array; // clipped samples, a ring
  private readonly mask: number;
  private readonly edges: EdgeDetector;
  private readonly cycles: CycleAssembler;
  private readonly ringing: RingingCorrector | null;
  private readonly rows: Row[] = [];
  private readonly values = new Float64Array(DATA_SLOTS);
  private readonly weakBelowFs: number;
  private readonly order: number;
  private readonly pendingSlack: number; // samples after a row's end with no next row: none comes
  private t = 0; // samples decoded
  private seq = 0; // rows made
  private pending = -1; // row waiting for its successor (ringing only)
  private pendingDeadline = 0; // samples: by then no successor can come
  lastFrameAt = -Infinity; // samples
  lastFlags = 0;
  frames = 0;
  gaps = 0;

  constructor(
    private readonly a: Analysis,
    readonly startSample: number, // the decode's first sample, counted from the first sample fed
    private readonly out: FrameRing,
    lowLatency: boolean,
  ) {
    const fs = a.sampleRateHz;
    this.inverse = new InverseCoupling(a.coupling, fs);
    const longest = fs / (NOMINAL_CYCLE_HZ * (1 - 2 * CYCLE_HZ_TOLERANCE)); // samples
    let size = 1024;
    while (size < 4 * longest + 1024) size *= 2;
    this.x = new Float64Array(size);
    this.clip = new Uint8Array(size);
    this.mask = size - 1;
    const period = a.periodSamples;
    const minSep = Math.max(2, Math.trunc((0.25 * period) / 2));
    this.edges = new EdgeDetector(a.syncSwingFs, minSep, this, lowLatency);
    this.cycles = new CycleAssembler(period, this);
    this.ringing = a.step ? new RingingCorrector(a.step) : null;
    for (let i = 0; i < ROWS; i++) this.rows.push(new Row());
    this.weakBelowFs = Math.max(WEAK_SWING_FS, 0.5 * a.syncSwingFs);
    this.order = a.coupling.order;
    this.pendingSlack = 1.25 * period + minSep + 64;
  }

  get samples(): number {
    return this.t;
  }

  get cycleHz(): number {
    return this.a.sampleRateHz / this.cycles.referencePeriod;
  }

  /** One sample of each input channel. */
  push(left: number, right: number): void {
    const a = this.a;
    const y = a.dataChannel === 0 ? left : right;
    const s = a.dataChannel === 0 ? right : left;
    const x = this.inverse.step(y);
    const i = this.t & this.mask;
    this.x[i] = a.dataSign < 0 ? -x : x;
    this.clip[i] = Math.abs(y) >= CLIP_FS || Math.abs(s) >= CLIP_FS ? 1 : 0;
    this.t++;
    this.edges.push(a.syncSign > 0 ? s : -s);
    if (this.pending >= 0 && this.t > this.pendingDeadline) {
      this.finish(this.pending, null);
    }
  }

  /** The input ended: decode what is buffered. */
  flush(): void {
    this.edges.flush();
    if (this.pending >= 0) this.finish(this.pending, null);
  }

  onEdge(pos: number, rising: boolean, step: number): void {
    this.cycles.onEdge(pos, rising, step);
  }

  onCycle(fall: number, rise: number, nextFall: number, swingFs: number): void {
    const first = Math.floor(fall);
    if (this.t - first + 2 > this.x.length) return; // longer than the ring: cannot be a cycle
    const seq = this.seq;
    const row = this.row(seq);
    const prev = seq > 0 ? this.row(seq - 1) : null;
    row.fall = fall;
    row.rise = rise;
    row.nextFall = nextFall;
    row.swingFs = swingFs;
    row.contiguous = prev !== null && Math.abs(fall - prev.nextFall) < 1.0;
    slotBounds(fall, rise, nextFall, row.bounds);
    slotWindows(row.bounds, row.wa, row.wb);
    slotLevels(this.x, this.mask, row.wa, row.wb, row.levels, row.centers);
    let clipped = false;
    const end = Math.min(Math.ceil(nextFall), this.t);
    for (let k = first; k < end; k++) {
      if (this.clip[k & this.mask]) {
        clipped = true;
        break;
      }
    }
    row.clipped = clipped;
    row.leakFinal = 0;
    this.seq++;
    if (this.ringing) {
      if (this.pending >= 0) this.finish(this.pending, row);
      this.pending = seq;
      this.pendingDeadline = nextFall + this.pendingSlack;
    } else {
      this.finish(seq, null);
    }
  }

  private row(seq: number): Row {
    return this.rows[seq % ROWS] as Row;
  }

  /** Row `seq` becomes a frame (or is dropped: nothing before it to anchor on). */
  private finish(seq: number, next: Row | null): void {
    if (seq === this.pending) this.pending = -1;
    const row = this.row(seq);
    const prev = seq > 0 ? this.row(seq - 1) : null;
    if (this.ringing) this.ringing.unmix(prev, row, next, row.unmixed);
    else row.unmixed.set(row.levels);
    if (!row.contiguous || prev === null) return;
    const parabola = this.order === 2 && prev.contiguous;
    const prev2 = parabola ? this.row(seq - 2) : null;
    reanchor(row, prev, prev2, this.order, this.values);
    let flags = 0;
    const gap = !prev.contiguous && this.frames > 0;
    if (gap) {
      flags |= FLAGS.gapBefore;
      this.gaps++;
    }
    if (row.clipped) flags |= FLAGS.clipped;
    if (row.swingFs < this.weakBelowFs) flags |= FLAGS.weakSignal;
    if (this.order === 2 && !parabola) flags |= FLAGS.notLocked;
    const fs = this.a.sampleRateHz;
    this.out.write((this.startSample + row.fall) / fs, flags, this.values);
    this.frames++;
    this.lastFlags = flags;
    this.lastFrameAt = this.t;
  }
}

/** The decoded frames waiting to be read: a ring of FRAME_STRIDE numbers per frame. */
class FrameRing {
  readonly data: Float64Array;
  head = 0;
  count = 0;
  dropped = 0; // frames overwritten before they were read

  constructor(readonly capacity: number) {
    this.data = new Float64Array(capacity * FRAME_STRIDE);
  }

  write(tS: number, flags: number, values: Float64Array): void {
    if (this.count === this.capacity) {
      this.head = (this.head + 1) % this.capacity;
      this.count--;
      this.dropped++;
    }
    const o = ((this.head + this.count) % this.capacity) * FRAME_STRIDE;
    const d = this.data;
    d[o + FRAME_T] = tS;
    d[o + FRAME_FLAGS] = flags;
    // the batch decoder keeps its values as float32: so do we, to give the same numbers
    for (let k = 0; k < DATA_SLOTS; k++) d[o + FRAME_VALUES + k] = Math.fround(values[k] as number);
    this.count++;
  }

  read(out: Float64Array, maxFrames: number): number {
    const n = Math.min(this.count, maxFrames, Math.floor(out.length / FRAME_STRIDE));
    for (let f = 0; f < n; f++) {
      const o = ((this.head + f) % this.capacity) * FRAME_STRIDE;
      for (let k = 0; k < FRAME_STRIDE; k++) out[f * FRAME_STRIDE + k] = this.data[o + k] as number;
    }
    this.head = (this.head + n) % this.capacity;
    this.count -= n;
    return n;
  }
}

function kHz(fs: number): string {
  return String(Number((fs / 1000).toFixed(2)));
}

/**
 * The live demultiplexer. Feed it both channels as they come (process), read the frames out
 * (readFrames: FRAME_STRIDE numbers each, t_s from the first sample fed, the flags of
 * shared/signal.json, the 15 slot values in full scale), and show `status` to the person.
 * Until the first analysis window is full nothing is decoded; then that window is decoded at
 * once and every later sample as it comes. flush() ends the recording: a window that never
 * filled is analysed as it is, and the last cycles are decided.
 *
 * A window too still to tell which sync edge starts the cycle leaves the status 'uncertain' (move
 * a limb to lock), and its evidence is pooled with the next window's.
 *
 * Options: board (an optional board profile, shared/boards); analysisSeconds (default
 * ANALYSIS_S, as the batch decoder); maxFramesBuffered (the
 * frame ring; when full the oldest frame goes); lowLatency (default true): a sync edge is decided
 * as soon as it is measured, so a frame is readable within a render quantum of its cycle's end;
 * false waits 1/8 cycle more, as the batch decoder's rule "of two edges closer than that the
 * larger wins" needs. The two give the same frames on every vector and fixture (tested); they
 * differ only where a glitch of the sync's size falls within 1/8 cycle of an edge.
 */
export class Demultiplexer {
  private readonly fs: number; // Hz
  private readonly winL: Float32Array; // the analysis window
  private readonly winR: Float32Array;
  private readonly minWindow: number; // samples the analysis needs at the least
  private readonly out: FrameRing;
  private readonly lowLatency: boolean;
  private winCount = 0;
  private fed = 0; // samples fed so far
  private stream: Stream | null = null;
  private analysis: Analysis | null = null;
  private trouble: DecodeError | null = null;
  private readonly board: BoardProfile | null;
  private evidence: EdgeEvidence | null = null; // of the windows too still to tell the start edge
  private finished = false;
  private lastLoud = -Infinity; // the last sample fed above SILENT_PEAK_FS
  private readonly state: DemuxStatus;

  constructor(
    sampleRateHz: number,
    options: {
      analysisSeconds?: number;
      maxFramesBuffered?: number;
      lowLatency?: boolean;
      board?: BoardProfile | null;
    } = {},
  ) {
    this.fs = sampleRateHz;
    this.board = options.board ?? null;
    const seconds = options.analysisSeconds ?? ANALYSIS_S;
    // the analysis needs MIN_CYCLES whole cycles and a little more (Python: analyse_file)
    this.minWindow = (sampleRateHz / NOMINAL_CYCLE_HZ) * (MIN_CYCLES + 2);
    const win = Math.max(Math.ceil(this.minWindow), Math.trunc(seconds * sampleRateHz));
    this.winL = new Float32Array(win);
    this.winR = new Float32Array(win);
    this.lowLatency = options.lowLatency ?? true;
    this.out = new FrameRing(Math.max(1, options.maxFramesBuffered ?? DEFAULT_FRAMES_BUFFERED));
    this.state = waitingStatus(sampleRateHz);
  }

  /** Feed consecutive samples of the two input channels (any length, e.g. 128 per quantum). */
  process(left: Float32Array, right: Float32Array): void {
    if (this.finished) return;
    const n = Math.min(left.length, right.length);
    let lastLoud = this.lastLoud;
    let i = 0;
    while (i < n) {
      const stream = this.stream;
      if (stream) {
        for (; i < n; i++) {
          const l = left[i] as number;
          const r = right[i] as number;
          if (Math.abs(l) > SILENT_PEAK_FS || Math.abs(r) > SILENT_PEAK_FS) lastLoud = this.fed + i;
          stream.push(l, r);
        }
        break;
      }
      const room = this.winL.length - this.winCount;
      const take = Math.min(room, n - i);
      for (let k = 0; k < take; k++, i++) {
        const l = left[i] as number;
        const r = right[i] as number;
        if (Math.abs(l) > SILENT_PEAK_FS || Math.abs(r) > SILENT_PEAK_FS) lastLoud = this.fed + i;
        this.winL[this.winCount + k] = l;
        this.winR[this.winCount + k] = r;
      }
      this.winCount += take;
      if (this.winCount === this.winL.length) this.analyseWindow();
    }
    this.fed += n;
    this.lastLoud = lastLoud;
  }

  /** Copy up to maxFrames decoded frames out (FRAME_STRIDE numbers each); returns how many. */
  readFrames(out: Float64Array, maxFrames: number): number {
    return this.out.read(out, maxFrames);
  }

  /** The recording ended: decode what is buffered (later process() calls are ignored). */
  flush(): void {
    if (this.finished) return;
    this.finished = true;
    if (!this.stream && this.winCount > 0) {
      if (this.winCount >= this.minWindow) this.analyseWindow();
      else if (!this.trouble) {
        this.trouble = new DecodeError(MESSAGES.tooShort(this.fed / this.fs), 'no-signal');
      }
    }
    if (this.stream) {
      this.stream.flush();
      if (this.stream.frames === 0) this.trouble = new DecodeError(MESSAGES.noCycle, 'no-sync');
    }
  }

  get status(): DemuxStatus {
    const s = this.state;
    const stream = this.stream;
    const a = this.analysis;
    s.frames = stream ? stream.frames : 0;
    s.gaps = stream ? stream.gaps : 0;
    if (a && stream) {
      s.cycleHz = stream.cycleHz;
      s.swappedChannels = a.swapped;
      s.syncPolarity = a.syncSign > 0 ? 'normal' : 'inverted';
      s.dataPolarity = a.dataSign > 0 ? 'normal' : 'inverted';
      s.dataPolarityFrom = a.dataPolarityFrom;
      s.startEdge = a.startEdge.decidedBy;
      s.coupling = { order: a.coupling.order, cornerHz: a.coupling.cornerHz, q: a.coupling.q };
      s.ringingCorrected = a.step !== null;
      const sinceFrame = (stream.samples - stream.lastFrameAt) / this.fs;
      if (this.trouble && this.finished) {
        s.state = this.trouble.trouble;
        s.message = this.trouble.message;
      } else if (sinceFrame > LOST_AFTER_S && !this.finished) {
        if ((this.fed - this.lastLoud) / this.fs > LOST_AFTER_S) {
          s.state = 'no-signal';
          s.message = 'the signal stopped: is the cable still plugged into the line-in?';
        } else {
          s.state = 'no-sync';
          s.message = 'lost the sync signal: is the right-channel cable connected?';
        }
      } else if (stream.lastFlags & FLAGS.clipped) {
        s.state = 'clipping';
        s.message = 'the signal clips: turn the line-in gain down';
      } else if (stream.lastFlags & FLAGS.weakSignal) {
        s.state = 'weak';
        s.message = 'the sync signal is weak: turn the line-in gain up or check the cable';
      } else {
        s.state = 'locked';
        s.message = `Locked · ${stream.cycleHz.toFixed(1)} Hz · ${kHz(this.fs)} kHz · 2 channels`;
      }
    } else if (this.trouble) {
      s.state = this.trouble.trouble;
      s.message = this.trouble.message;
    } else if (this.fed > 0) {
      s.state = 'analysing';
      s.message = 'listening to the signal…';
    }
    return { ...s, coupling: s.coupling ? { ...s.coupling } : null };
  }

  /** Analyse the window; on success decode it and stream on, else try the next window. */
  private analyseWindow(): void {
    const n = this.winCount;
    try {
      const a = analyse(this.winL, this.winR, n, this.fs, this.board, this.evidence);
      this.analysis = a;
      this.trouble = null;
      const windowStart = this.windowStartSample();
      const stream = new Stream(a, windowStart, this.out, this.lowLatency);
      for (let i = 0; i < n; i++) stream.push(this.winL[i] as number, this.winR[i] as number);
      this.stream = stream;
    } catch (err) {
      if (!(err instanceof DecodeError)) throw err;
      this.trouble = err;
      if (err instanceof UncertainStartEdge) this.evidence = err.evidence;
    }
    this.windowsDone++;
    this.winCount = 0;
  }

  private windowsDone = 0;

  /** The first sample of the current analysis window, counted from the first sample fed. */
  private windowStartSample(): number {
    return this.windowsDone * this.winL.length;
  }
}
