/**
 * The peak timeline's `dtw` off the page's main thread (issue 14): jobs (plain data, their
 * Float64Arrays transferred) go to one module worker, retimeDtw.worker.ts, which answers each
 * with `DtwWorkerState.answer`: the same `dtwKnotsFor` the tests and Node call synchronously.
 *
 * One worker for the page, not one per edit: `DtwRunner` spawns it once and keeps it. The take's
 * frames and the clip's sensor points go to it once (each under a key) and stay there; a job
 * carries only its span, pairs and those keys. Every job has an id; a newer one supersedes the
 * older: a job still waiting is dropped before it is posted, a job already running in the worker
 * (a synchronous computation: it cannot be interrupted without ending the worker) finishes
 * there and its answer, under a stale id, is dropped. Either way the stale job's promise rejects
 * at once with DtwSuperseded, and the newest job is posted as soon as the worker is free.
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

/** Jobs in one long-lived Web Worker; the newest job wins (see above). */
export class DtwRunner {
  private worker: Worker | null = null;
  private running: number | null = null; // the id of the job the worker is computing
  private current: Job | null = null; // the job whose answer will be delivered, if any
  private next: Job | null = null; // the job waiting for the worker
  private nextId = 1;
  private sent: { frames: Frames | null; points: Float64Array | null } = {
    frames: null,
    points: null,
  };
  private keys = { frames: 0, points: 0 };
  /** How many workers were spawned and jobs posted (for the tests). */
  readonly counts = { spawned: 0, posted: 0 };

  constructor(private readonly spawn: () => Worker) {}

  run(inputs: DtwInputs, frames: Frames, pairs: readonly TimedPair[]): Promise<DtwKnots> {
    this.supersede();
    return new Promise<DtwKnots>((resolve, reject) => {
      this.next = { id: this.nextId++, inputs, frames, pairs, resolve, reject };
      this.pump();
    });
  }

  /** Ends the job waiting or running, if any: its promise rejects with DtwSuperseded. */
  cancel(): void {
    this.supersede();
  }

  /** Ends the worker (the page left). */
  dispose(): void {
    this.supersede();
    this.worker?.terminate();
    this.worker = null;
    this.running = null;
  }

  private supersede(): void {
    for (const job of [this.current, this.next]) job?.reject(new DtwSuperseded());
    this.current = null;
    this.next = null;
  }

  private ensureWorker(): Worker {
    if (this.worker) return this.worker;
    const worker = this.spawn();
    this.counts.spawned++;
    this.sent = { frames: null, points: null };
    worker.onmessage = (event: MessageEvent<DtwReply>) => {
      const reply = event.data;
      if (reply.id === this.running) this.running = null;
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
      this.worker?.terminate();
      this.worker = null;
      this.running = null;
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
    this.running = job.id;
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
