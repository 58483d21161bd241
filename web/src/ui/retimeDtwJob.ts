/**
 * The peak timeline's `dtw` off the page's main thread (issue 14): jobs (plain data, their
 * Float64Arrays transferred) go to one module worker, retimeDtw.worker.ts, which answers each
 * with `DtwWorkerState.answer`: the same `dtwKnotsFor` the tests and Node call synchronously.
 *
 * One worker for the page, not one per edit: `DtwRunner` spawns it once and keeps it. The take's
 * frames and the clip's sensor points go to it once (each under a key) and stay there; a job
 * carries only its span, pairs and those keys. Every job has an id; a newer one supersedes the
 * older: a job still waiting is dropped before it is posted; the stale job's promise rejects at
 * once with DtwSuperseded, and the newest job is posted as soon as the worker is free.
 *
 * A job already running in the worker is a synchronous computation (0.1–2.3 s): it cannot be
 * stopped but by ending the worker, and a fresh worker costs: its start, the take's frames and
 * the clip's points sent again, and above all its first job runs on cold code (V8 compiles the
 * hot loops anew in each worker: 1.2–2× a kept worker's time; web/bench/retime-dtw-edits.ts).
 * So a stale job (nobody waits for its answer) is ended only when that pays: once the edits
 * have paused for SETTLE_MS (edits in quick succession are judged once, after the last), while a
 * newer job waits, if the stale job's expected rest is longer than what the newer job would
 * lose in a fresh worker (its time there over its time in the kept one, at least FRESH_MIN_MS).
 * Both come from the jobs this runner has timed, by kind (with pins or without: a job without
 * pins tries more starts and takes about twice as long), in a kept worker and as a fresh
 * worker's first; a job running a quarter past its expected time is expected to run half as
 * long again. Otherwise the newer job waits for the one worker, which keeps what it holds (the
 * common case: an edit while it idles).
 */
import type { TimedPair } from '../mocap/pairs';
import type { Frames } from '../session/framesBinary';
import { dtwKnotsFor, type DtwInputs } from './retimeDtw';

/** What the worker keeps between jobs: the take's frames and the clip's points, by key. */
export interface DtwData {
  framesKey: number;
  frames?: Frames; // sent with the first job that needs them
  pointsKey: number;
  points?: Float64Array;
  rotations?: Float64Array; // the points' bones' orientations, sent with them (turn channels)
}

export interface DtwRequest extends DtwData {
  id: number;
  inputs: Omit<DtwInputs, 'points' | 'rotations'>;
  pairs: TimedPair[];
}

export type DtwKnots = { takeT: number[]; sourceT: number[] } | null;

export type DtwReply = { id: number; knots: DtwKnots } | { id: number; error: string };

/**
 * A job as posted: its span and pairs, and the frames / points only when the worker does not
 * hold them yet (copies of the page's arrays, which stay usable there, and their buffers).
 */
export function dtwRequest(
  id: number,
  inputs: DtwInputs,
  frames: Frames,
  pairs: readonly TimedPair[],
  keys: { framesKey: number; pointsKey: number; sendFrames: boolean; sendPoints: boolean } = {
    framesKey: 1,
    pointsKey: 1,
    sendFrames: true,
    sendPoints: true,
  },
): { request: DtwRequest; transfer: ArrayBuffer[] } {
  const transfer: ArrayBufferLike[] = [];
  const request: DtwRequest = {
    id,
    inputs: {
      span: { ...inputs.span },
      K: inputs.K,
      sensors: [...inputs.sensors],
      clip: { fps: inputs.clip.fps },
    },
    pairs: pairs.map((p) => ({ take_t: p.take_t, source_t: p.source_t, pinned: p.pinned })),
    framesKey: keys.framesKey,
    pointsKey: keys.pointsKey,
  };
  if (keys.sendPoints) {
    request.points = Float64Array.from(inputs.points);
    transfer.push(request.points.buffer);
    if (inputs.rotations) {
      request.rotations = Float64Array.from(inputs.rotations);
      transfer.push(request.rotations.buffer);
    }
  }
  if (keys.sendFrames) {
    const t = Float64Array.from(frames.t);
    const columns = frames.columns.map((c) => Float32Array.from(c));
    const flags = Uint8Array.from(frames.flags);
    request.frames = { n: frames.n, t, columns, flags, calibrated: frames.calibrated };
    transfer.push(t.buffer, flags.buffer, ...columns.map((c) => c.buffer));
  }
  return { request, transfer: transfer as ArrayBuffer[] };
}

/** The worker's side: the data it holds, and its answer to one job. */
export class DtwWorkerState {
  private frames: { key: number; frames: Frames } | null = null;
  private points: { key: number; points: Float64Array; rotations?: Float64Array } | null = null;

  answer(request: DtwRequest): DtwReply {
    if (request.frames) this.frames = { key: request.framesKey, frames: request.frames };
    if (request.points) {
      this.points = { key: request.pointsKey, points: request.points };
      if (request.rotations) this.points.rotations = request.rotations;
    }
    try {
      const frames = this.frames?.key === request.framesKey ? this.frames.frames : null;
      const held = this.points?.key === request.pointsKey ? this.points : null;
      if (!frames || !held) throw new Error('the dtw worker lost the take or the clip');
      const inputs: DtwInputs = { ...request.inputs, points: held.points };
      if (held.rotations) inputs.rotations = held.rotations;
      return { id: request.id, knots: dtwKnotsFor(inputs, frames, request.pairs) };
    } catch (error) {
      return { id: request.id, error: (error as Error).message ?? String(error) };
    }
  }
}

/** Thrown (as the promise's rejection) when a newer job or `cancel` superseded this one. */
export class DtwSuperseded extends Error {
  constructor() {
    super('superseded by a newer edit');
    this.name = 'DtwSuperseded';
  }
}

interface Job {
  id: number;
  inputs: DtwInputs;
  frames: Frames;
  pairs: readonly TimedPair[];
  resolve: (knots: DtwKnots) => void;
  reject: (error: Error) => void;
}

/** The edits' pause before a stale job's worker may be ended, ms. */
export const SETTLE_MS = 120;
/** A fresh worker's extra cost over a kept one until this runner has timed a job, ms. */
export const FRESH_EXTRA_MS = 200;
/** ... and at least (its start and the take sent: a short take's job is mostly that), ms. */
export const FRESH_MIN_MS = 100;
/** A fresh worker's first job over the same job in a kept worker until timed (1.6–1.7 in V8). */
export const COLD_FACTOR = 1.6;

type Kind = 'pinned' | 'free';
const kindOf = (pairs: readonly TimedPair[]): Kind =>
  pairs.some((p) => p.pinned) ? 'pinned' : 'free';

export interface DtwRunnerOptions {
  /** false: never end a running job (a stale one runs to its end, the runner before). */
  restart?: boolean;
  /** The clock, ms (performance.now). */
  now?: () => number;
}

/** Jobs in one long-lived Web Worker; the newest job wins (see above). */
export class DtwRunner {
  private worker: Worker | null = null;
  private jobsInWorker = 0; // posted to this worker
  private running: { id: number; sinceMs: number; fresh: boolean; kind: Kind } | null = null;
  private current: Job | null = null; // the job whose answer will be delivered, if any
  private next: Job | null = null; // the job waiting for the worker
  private nextId = 1;
  private sent: { frames: Frames | null; points: Float64Array | null } = {
    frames: null,
    points: null,
  };
  private keys = { frames: 0, points: 0 };
  private restartTimer: ReturnType<typeof setTimeout> | null = null;
  private readonly restart: boolean;
  private readonly now: () => number;
  /** Timed jobs by kind, ms: in a kept worker (smoothed), the last first job of a fresh one. */
  private timed: Record<Kind, { keptMs: number | null; freshMs: number | null }> = {
    pinned: { keptMs: null, freshMs: null },
    free: { keptMs: null, freshMs: null },
  };
  /** How many workers were spawned, ended for a stale job, and jobs posted (for the tests). */
  readonly counts = { spawned: 0, restarted: 0, posted: 0 };

  constructor(
    private readonly spawn: () => Worker,
    options: DtwRunnerOptions = {},
  ) {
    this.restart = options.restart ?? true;
    this.now = options.now ?? (() => performance.now());
  }

  run(inputs: DtwInputs, frames: Frames, pairs: readonly TimedPair[]): Promise<DtwKnots> {
    this.supersede();
    return new Promise<DtwKnots>((resolve, reject) => {
      this.next = { id: this.nextId++, inputs, frames, pairs, resolve, reject };
      this.pump();
      this.judgeStaleIn(SETTLE_MS); // a newer edit within it judges again
    });
  }

  /** Ends the job waiting or running, if any: its promise rejects with DtwSuperseded. */
  cancel(): void {
    this.supersede();
  }

  /** Ends the worker (the page left). */
  dispose(): void {
    this.supersede();
    this.clearTimer();
    this.worker?.terminate();
    this.worker = null;
    this.running = null;
  }

  /** A fresh worker's first job over the same in a kept worker (as timed, else COLD_FACTOR). */
  coldFactor(): number {
    for (const t of Object.values(this.timed)) {
      if (t.keptMs !== null && t.freshMs !== null) return Math.max(1, t.freshMs / t.keptMs);
    }
    return COLD_FACTOR;
  }

  /** A job's expected time, ms, in a kept worker or as a fresh one's first; null: not timed. */
  expectedMs(kind: Kind, fresh: boolean): number | null {
    const t = this.timed[kind];
    const kept = t.keptMs ?? (t.freshMs !== null ? t.freshMs / this.coldFactor() : null);
    if (kept === null) return null;
    return fresh ? (t.freshMs ?? kept * this.coldFactor()) : kept;
  }

  /** What the waiting job would lose in a fresh worker, ms. */
  freshExtraMs(kind: Kind): number {
    const kept = this.expectedMs(kind, false);
    return kept === null ? FRESH_EXTRA_MS : Math.max(FRESH_MIN_MS, (this.coldFactor() - 1) * kept);
  }

  private supersede(): void {
    for (const job of [this.current, this.next]) job?.reject(new DtwSuperseded());
    this.current = null;
    this.next = null;
  }

  private clearTimer(): void {
    if (this.restartTimer !== null) clearTimeout(this.restartTimer);
    this.restartTimer = null;
  }

  private judgeStaleIn(ms: number): void {
    this.clearTimer();
    if (!this.restart || !this.running || this.current || !this.next) return;
    this.restartTimer = setTimeout(() => {
      this.restartTimer = null;
      this.judgeStale();
    }, ms);
  }

  /**
   * A stale job runs and a newer one waits: the worker is ended (and the newer job posted to a
   * fresh one) when the stale job's expected rest exceeds a fresh worker's extra cost; else it
   * is judged again when it should have ended.
   */
  private judgeStale(): void {
    const r = this.running;
    const next = this.next;
    if (!r || this.current || !next) return;
    const ranMs = this.now() - r.sinceMs;
    const expected = this.expectedMs(r.kind, r.fresh);
    // its rest: as timed, until it runs a quarter past that; then (or untimed) half as long again
    const late = expected === null || ranMs >= 1.25 * expected;
    const restMs = late ? ranMs / 2 : Math.max(expected - ranMs, 0);
    if (restMs > this.freshExtraMs(kindOf(next.pairs))) {
      this.worker?.terminate();
      this.worker = null;
      this.running = null;
      this.counts.restarted++;
      this.pump(); // the waiting job, in a fresh worker
    } else {
      this.judgeStaleIn(Math.max(late ? restMs : 1.25 * expected - ranMs, 10));
    }
  }

  private ensureWorker(): Worker {
    if (this.worker) return this.worker;
    const worker = this.spawn();
    this.counts.spawned++;
    this.jobsInWorker = 0;
    this.sent = { frames: null, points: null };
    worker.onmessage = (event: MessageEvent<DtwReply>) => {
      if (this.worker !== worker) return; // an ended worker's last word
      const reply = event.data;
      const r = this.running;
      if (reply.id === r?.id) {
        this.running = null;
        this.clearTimer();
        const ms = this.now() - r.sinceMs;
        const t = this.timed[r.kind];
        if (r.fresh) t.freshMs = ms;
        else t.keptMs = t.keptMs === null ? ms : 0.5 * (t.keptMs + ms);
      }
      const job = this.current;
      if (job?.id === reply.id) {
        this.current = null;
        if ('error' in reply) job.reject(new Error(reply.error));
        else job.resolve(reply.knots);
      } // else stale: dropped
      this.pump();
    };
    worker.onerror = (event: ErrorEvent) => {
      // the worker itself failed: the job in it fails, the next job gets a fresh worker
      event.preventDefault?.();
      if (this.worker !== worker) return;
      worker.terminate();
      this.worker = null;
      this.running = null;
      this.clearTimer();
      const job = this.current;
      this.current = null;
      job?.reject(new Error(event.message || 'the dtw worker failed'));
      this.pump();
    };
    this.worker = worker;
    return worker;
  }

  /** Posts the waiting job when the worker is free. */
  private pump(): void {
    const job = this.next;
    if (!job || this.running !== null) return;
    this.next = null;
    const worker = this.ensureWorker();
    const sendFrames = this.sent.frames !== job.frames;
    const sendPoints = this.sent.points !== job.inputs.points;
    if (sendFrames) this.keys.frames++;
    if (sendPoints) this.keys.points++;
    const { request, transfer } = dtwRequest(job.id, job.inputs, job.frames, job.pairs, {
      framesKey: this.keys.frames,
      pointsKey: this.keys.points,
      sendFrames,
      sendPoints,
    });
    this.sent = { frames: job.frames, points: job.inputs.points };
    this.running = {
      id: job.id,
      sinceMs: this.now(),
      fresh: this.jobsInWorker === 0,
      kind: kindOf(job.pairs),
    };
    this.jobsInWorker++;
    this.current = job;
    this.counts.posted++;
    worker.postMessage(request, transfer);
  }
}

/** The page's runner: a module worker built by Vite. */
export function pageDtwRunner(): DtwRunner {
  return new DtwRunner(
    () => new Worker(new URL('./retimeDtw.worker.ts', import.meta.url), { type: 'module' }),
  );
}
