/**
 * The live demultiplexer: two channels in, one frame per cycle out (DESIGN.md sections 1-2).
 * The batch twin is server/accmocap/decode/stream.py (CycleCutter and FrameAssembler); the
 * shared vectors (shared/vectors/demux.decode) hold the two to the same frames.
 *
 * 1. Analysis (analysis.ts) on the first window of audio (ANALYSIS_S, or what the caller asks
 *    for, or the whole input if it ends sooner): which channel is the sync, the polarities, the
 *    cycle rate, the coupling and the ringing. A window that says no (silence, no sync) is
 *    dropped and the next one tried, like the batch decoder's analyse_file. On the audio thread
 *    the window is handed to a worker (analysisHandoff.ts) and the Analysis comes back as data.
 * 2. Streaming, sample by sample: the data channel through the inverse coupling into a ring, the
 *    sync into the edge detector (edges.ts), edges into cycles (cycles.ts), each cycle's settled
 *    slot windows averaged (slots.ts), the ringing unmixed where it matters (ringing.ts, with
 *    the next cycle as context), the cycle re-anchored on its neighbours' references
 *    (reanchor.ts), flagged, and written to the frame ring.
 *
 * Every buffer is allocated in the constructor or once after the analysis: process() allocates
 * nothing and, with the analysis handed out, does a bounded amount of work, so it can run on
 * the audio thread.
 */
import { analyse, ANALYSIS_S, MIN_CYCLES, UncertainStartEdge, type Analysis } from './analysis';
import type { AnalysisReply, AnalysisRequest } from './analysisHandoff';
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

/** What a Demultiplexer is asked to be. */
export interface DemuxOptions {
  analysisSeconds?: number; // s of the analysis window (default ANALYSIS_S, as the batch decoder)
  maxFramesBuffered?: number; // frames the output ring holds; when full the oldest frame goes
  lowLatency?: boolean; // default true, see the class comment
  board?: BoardProfile | null; // an optional board profile (shared/boards)
  /**
   * Hand every full analysis window to another thread instead of analysing it here (the audio
   * thread must not stall for its seconds of CPU); the answer comes back through
   * acceptAnalysis(). `transfer` lists the request's buffers, to be transferred, not copied.
   */
  handOff?: (request: AnalysisRequest, transfer: ArrayBuffer[]) => void;
  catchUpSamples?: number; // with handOff: samples decoded per process() beyond its own input
  backlogSeconds?: number; // with handOff: s of input held while the analysis is away
}

/** With handOff, samples decoded per process() call beyond its own input while behind: 16
 * render quanta, under 6 % of the audio thread at >= 300x real time, and a 5 s backlog (a 3 s
 * window and 2 s of analysis) caught up in about 0.3 s. */
const DEFAULT_CATCH_UP_SAMPLES = 16 * 128;
/** With handOff, input held while the analysis is away (s): its 0.5-4 s of CPU, twice over. */
const DEFAULT_BACKLOG_S = 10;
/** The analysis window's most samples (6 s at 96 kHz), whatever the rate: analysis.py's
 * MAX_ANALYSIS_SAMPLES. */
const MAX_ANALYSIS_SAMPLES = 576_000;
/** Without handOff, the input ring beyond the window (samples; longer inputs go in pieces). */
const INLINE_PIECE = 8192;

/**
 * The live demultiplexer. Feed it both channels as they come (process), read the frames out
 * (readFrames: FRAME_STRIDE numbers each, t_s from the first sample fed, the flags of
 * shared/signal.json, the 15 slot values in full scale), and show `status` to the person.
 * Until the first analysis window is full nothing is decoded; then that window is decoded and
 * every later sample as it comes. flush() ends the recording: a window that never filled is
 * analysed as it is, and the last cycles are decided; `done` says when all of it is decoded.
 *
 * A window too still to tell which sync edge starts the cycle leaves the status 'uncertain' (move
 * a limb to lock), and its evidence is pooled with the next window's.
 *
 * Input goes into a ring first, and the stream decodes from it. Without `handOff` the window is
 * analysed in the process() call that fills it and everything is decoded at once. With it the
 * window goes out as an AnalysisRequest (analysisHandoff.ts), the ring keeps the input meanwhile
 * (backlogSeconds), and once acceptAnalysis() has the answer the stream catches up by
 * catchUpSamples per call: no call ever does more than its bounded share, and the frames are the
 * same as without handOff (tested). Should the answer take longer than the ring holds, the
 * oldest input goes and the stream starts after it.
 *
 * lowLatency (default true): a sync edge is decided as soon as it is measured, so a frame is
 * readable within a render quantum of its cycle's end; false waits 1/8 cycle more, as the batch
 * decoder's rule "of two edges closer than that the larger wins" needs. The two give the same
 * frames on every vector and fixture (tested); they differ only where a glitch of the sync's
 * size falls within 1/8 cycle of an edge.
 */
export class Demultiplexer {
  private readonly fs: number; // Hz
  private readonly window: number; // samples per analysis window
  private readonly minWindow: number; // samples the analysis needs at the least
  private readonly ringL: Float32Array; // input not yet decoded (and the window being analysed)
  private readonly ringR: Float32Array;
  private winL: Float32Array | null; // the window, contiguous, for the analysis (away with it)
  private winR: Float32Array | null;
  private readonly out: FrameRing;
  private readonly lowLatency: boolean;
  private readonly handOff: DemuxOptions['handOff'] | null;
  private readonly catchUp: number; // samples per process() beyond its input
  private fed = 0; // samples fed so far
  private windowStart = 0; // first sample of the window being filled or analysed
  private decoded = 0; // samples the stream has taken
  private lostUntil = 0; // samples before this were overwritten in the ring before being used
  private attempt = 0; // windows analysed so far
  private awaiting = 0; // samples of the window handed out and not answered yet (0: none)
  private stream: Stream | null = null;
  private analysis: Analysis | null = null;
  private trouble: DecodeError | null = null;
  private readonly board: BoardProfile | null;
  private evidence: EdgeEvidence | null = null; // of the windows too still to tell the start edge
  private finished = false; // flush() was called
  private ended = false; // and everything is decoded
  private lastLoud = -Infinity; // the last sample fed above SILENT_PEAK_FS
  private readonly state: DemuxStatus;

  constructor(sampleRateHz: number, options: DemuxOptions = {}) {
    this.fs = sampleRateHz;
    this.board = options.board ?? null;
    const seconds = options.analysisSeconds ?? ANALYSIS_S;
    // the analysis needs MIN_CYCLES whole cycles and a little more (Python: analyse_file)
    this.minWindow = (sampleRateHz / NOMINAL_CYCLE_HZ) * (MIN_CYCLES + 2);
    // in samples at most MAX_ANALYSIS_SAMPLES, as analyse_file's window (Python twin)
    const samples = Math.min(Math.trunc(seconds * sampleRateHz), MAX_ANALYSIS_SAMPLES);
    this.window = Math.max(Math.ceil(this.minWindow), samples);
    this.handOff = options.handOff ?? null;
    this.catchUp = this.handOff ? (options.catchUpSamples ?? DEFAULT_CATCH_UP_SAMPLES) : Infinity;
    const backlog = this.handOff
      ? Math.ceil((options.backlogSeconds ?? DEFAULT_BACKLOG_S) * sampleRateHz)
      : INLINE_PIECE;
    this.ringL = new Float32Array(this.window + backlog);
    this.ringR = new Float32Array(this.window + backlog);
    this.winL = new Float32Array(this.window);
    this.winR = new Float32Array(this.window);
    this.lowLatency = options.lowLatency ?? true;
    this.out = new FrameRing(Math.max(1, options.maxFramesBuffered ?? DEFAULT_FRAMES_BUFFERED));
    this.state = waitingStatus(sampleRateHz);
  }

  /** Feed consecutive samples of the two input channels (any length, e.g. 128 per quantum). */
  process(left: Float32Array, right: Float32Array): void {
    if (this.finished) return;
    const n = Math.min(left.length, right.length);
    const cap = this.ringL.length;
    let lastLoud = this.lastLoud;
    let i = 0;
    while (i < n) {
      let room = cap - (this.fed - this.oldestNeeded());
      if (room === 0) room = this.overwrite(n - i);
      const take = Math.min(room, n - i);
      let pos = this.fed % cap;
      for (let k = 0; k < take; k++, i++, pos++) {
        if (pos === cap) pos = 0;
        const l = left[i] as number;
        const r = right[i] as number;
        if (Math.abs(l) > SILENT_PEAK_FS || Math.abs(r) > SILENT_PEAK_FS) lastLoud = this.fed + k;
        this.ringL[pos] = l;
        this.ringR[pos] = r;
      }
      this.fed += take;
      if (!this.handOff) this.advance(Infinity);
    }
    this.lastLoud = lastLoud;
    if (this.handOff) this.advance(n + this.catchUp);
  }

  /** The answer to the AnalysisRequest handed out (another thread's answerAnalysis()). */
  acceptAnalysis(reply: AnalysisReply): void {
    if (this.awaiting === 0 || reply.attempt !== this.attempt) return; // not ours
    const n = this.awaiting;
    this.awaiting = 0;
    this.winL = reply.left;
    this.winR = reply.right;
    this.attempt++;
    if (reply.analysis) this.startStream(reply.analysis);
    else {
      const error = reply.error ?? { message: MESSAGES.noSync, trouble: 'no-sync', evidence: null };
      this.trouble = new DecodeError(error.message, error.trouble);
      if (error.evidence) this.evidence = error.evidence;
      this.windowStart = Math.max(this.windowStart + n, this.lostUntil);
    }
    if (this.finished) this.end();
  }

  /** Copy up to maxFrames decoded frames out (FRAME_STRIDE numbers each); returns how many. */
  readFrames(out: Float64Array, maxFrames: number): number {
    return this.out.read(out, maxFrames);
  }

  /** Frames decoded and not read yet. */
  get framesReady(): number {
    return this.out.count;
  }

  /** Samples fed and not decoded yet (the backlog of a handed-out analysis, while it lasts). */
  get behind(): number {
    return this.fed - (this.stream ? this.decoded : this.windowStart);
  }

  /** flush() was called and everything fed has been decoded (with handOff: once answered). */
  get done(): boolean {
    return this.ended;
  }

  /** The recording ended: decode what is buffered (later process() calls are ignored). */
  flush(): void {
    if (this.finished) return;
    this.finished = true;
    this.end();
  }

  get status(): DemuxStatus {
    const s = this.state;
    const stream = this.stream;
    const a = this.analysis;
    s.frames = stream ? stream.frames : 0;
    s.gaps = stream ? stream.gaps : 0;
    // while a stream catches up (handOff) its news is old: it is still listening
    if (a && stream && (this.behind === 0 || this.finished)) {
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

  /** The first sample the ring must still hold. */
  private oldestNeeded(): number {
    return Math.max(this.stream ? this.decoded : this.windowStart, this.lostUntil);
  }

  /**
   * The ring is full: only with handOff, while the answer takes longer than backlogSeconds (once
   * the stream runs it takes more than comes in). The oldest input makes room for `want` more.
   */
  private overwrite(want: number): number {
    const room = Math.min(want, this.ringL.length);
    this.lostUntil = this.fed + room - this.ringL.length;
    return room;
  }

  /** Analyse windows and decode, at most `budget` samples of the stream. */
  private advance(budget: number): void {
    for (;;) {
      const stream = this.stream;
      if (stream) {
        const m = Math.min(this.fed - this.decoded, budget);
        if (m > 0) this.decode(stream, m);
        return;
      }
      if (this.awaiting > 0 || this.ended) return;
      const n = this.windowReady();
      if (n === 0) return;
      this.analyseWindow(n);
    }
  }

  /** Samples of the next window to analyse now (0: none yet). */
  private windowReady(): number {
    const avail = this.fed - this.windowStart;
    if (avail >= this.window) return this.window;
    if (this.finished && avail > 0) {
      if (avail >= this.minWindow) return avail;
      if (!this.trouble) {
        this.trouble = new DecodeError(MESSAGES.tooShort(this.fed / this.fs), 'no-signal');
      }
      this.windowStart = this.fed;
    }
    return 0;
  }

  /** Analyse samples [windowStart, windowStart + n): here, or handed out. */
  private analyseWindow(n: number): void {
    const winL = this.winL as Float32Array;
    const winR = this.winR as Float32Array;
    const cap = this.ringL.length;
    const from = this.windowStart % cap;
    const first = Math.min(n, cap - from);
    winL.set(this.ringL.subarray(from, from + first));
    winR.set(this.ringR.subarray(from, from + first));
    if (first < n) {
      winL.set(this.ringL.subarray(0, n - first), first);
      winR.set(this.ringR.subarray(0, n - first), first);
    }
    if (this.handOff) {
      this.awaiting = n;
      this.winL = null;
      this.winR = null;
      const request: AnalysisRequest = {
        type: 'analyse',
        attempt: this.attempt,
        left: winL,
        right: winR,
        n,
        sampleRateHz: this.fs,
        board: this.board,
        evidence: this.evidence,
      };
      this.handOff(request, [winL.buffer as ArrayBuffer, winR.buffer as ArrayBuffer]);
      return;
    }
    this.attempt++;
    try {
      this.startStream(analyse(winL, winR, n, this.fs, this.board, this.evidence));
    } catch (err) {
      if (!(err instanceof DecodeError)) throw err;
      this.trouble = err;
      if (err instanceof UncertainStartEdge) this.evidence = err.evidence;
      this.windowStart += n;
    }
  }

  /** The window said yes: stream from its first sample (or the first one still held). */
  private startStream(a: Analysis): void {
    this.analysis = a;
    this.trouble = null;
    const start = Math.max(this.windowStart, this.lostUntil);
    this.stream = new Stream(a, start, this.out, this.lowLatency);
    this.decoded = start;
  }

  /** Push the next `m` samples of the ring through the stream. */
  private decode(stream: Stream, m: number): void {
    const cap = this.ringL.length;
    let pos = this.decoded % cap;
    for (let k = 0; k < m; k++, pos++) {
      if (pos === cap) pos = 0;
      stream.push(this.ringL[pos] as number, this.ringR[pos] as number);
    }
    this.decoded += m;
  }

  /** After flush(): decode everything left and decide the last cycles, unless still waiting. */
  private end(): void {
    this.advance(Infinity);
    if (this.ended || this.awaiting > 0) return;
    this.ended = true;
    if (this.stream) {
      this.stream.flush();
      if (this.stream.frames === 0) this.trouble = new DecodeError(MESSAGES.noCycle, 'no-sync');
    }
  }
}
