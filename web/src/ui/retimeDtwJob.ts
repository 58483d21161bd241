/**
 * The peak timeline's `dtw` off the page's main thread (issue 14): the request (plain data, its
 * Float64Arrays transferred) goes to retimeDtw.worker.ts, which answers with `answerDtw`, the
 * same `dtwKnotsFor` the tests and Node call synchronously. `DtwRunner` runs one at a time: a
 * newer request ends the running worker (its result is never delivered) and starts a fresh one.
 */
import type { TimedPair } from '../mocap/pairs';
import type { Frames } from '../session/framesBinary';
import { dtwKnotsFor, type DtwInputs } from './retimeDtw';

export interface DtwRequest {
  id: number;
  inputs: DtwInputs;
  frames: Frames;
  pairs: TimedPair[];
}

export type DtwKnots = { takeT: number[]; sourceT: number[] } | null;

export type DtwReply = { id: number; knots: DtwKnots } | { id: number; error: string };

/** The request as posted: copies of the page's arrays (they stay usable there), and their buffers. */
export function dtwRequest(
  id: number,
  inputs: DtwInputs,
  frames: Frames,
  pairs: readonly TimedPair[],
): { request: DtwRequest; transfer: ArrayBuffer[] } {
  const points = Float64Array.from(inputs.points);
  const t = Float64Array.from(frames.t);
  const columns = frames.columns.map((c) => Float32Array.from(c));
  const flags = Uint8Array.from(frames.flags);
  const request: DtwRequest = {
    id,
    inputs: {
      span: { ...inputs.span },
      points,
      K: inputs.K,
      sensors: [...inputs.sensors],
      clip: { fps: inputs.clip.fps },
    },
    frames: { n: frames.n, t, columns, flags, calibrated: frames.calibrated },
    pairs: pairs.map((p) => ({ take_t: p.take_t, source_t: p.source_t, pinned: p.pinned })),
  };
  const transfer = [points.buffer, t.buffer, flags.buffer, ...columns.map((c) => c.buffer)];
  return { request, transfer: transfer as ArrayBuffer[] };
}

/** What the worker answers to one request. */
export function answerDtw(request: DtwRequest): DtwReply {
  try {
    return { id: request.id, knots: dtwKnotsFor(request.inputs, request.frames, request.pairs) };
  } catch (error) {
    return { id: request.id, error: (error as Error).message ?? String(error) };
  }
}

/** Thrown (as the promise's rejection) when a newer request or `cancel` superseded this one. */
export class DtwSuperseded extends Error {
  constructor() {
    super('superseded by a newer edit');
    this.name = 'DtwSuperseded';
  }
}

interface Pending {
  id: number;
  resolve: (knots: DtwKnots) => void;
  reject: (error: Error) => void;
}

/** One dtw at a time in a Web Worker; a newer run or `cancel` ends the running one. */
export class DtwRunner {
  private worker: Worker | null = null;
  private pending: Pending | null = null;
  private nextId = 1;

  constructor(private readonly spawn: () => Worker) {}

  run(inputs: DtwInputs, frames: Frames, pairs: readonly TimedPair[]): Promise<DtwKnots> {
    this.cancel();
    const id = this.nextId++;
    const { request, transfer } = dtwRequest(id, inputs, frames, pairs);
    const worker = this.spawn();
    this.worker = worker;
    return new Promise<DtwKnots>((resolve, reject) => {
      this.pending = { id, resolve, reject };
      worker.onmessage = (event: MessageEvent<DtwReply>) => {
        const reply = event.data;
        if (this.pending?.id !== reply.id) return; // stale: dropped
        this.pending = null;
        this.stop();
        if ('error' in reply) reject(new Error(reply.error));
        else resolve(reply.knots);
      };
      worker.onerror = (event: ErrorEvent) => {
        if (this.pending?.id !== id) return;
        this.pending = null;
        this.stop();
        reject(new Error(event.message || 'the dtw worker failed'));
      };
      worker.postMessage(request, transfer);
    });
  }

  /** Ends the running dtw, if any; its promise rejects with DtwSuperseded. */
  cancel(): void {
    const pending = this.pending;
    this.pending = null;
    this.stop();
    pending?.reject(new DtwSuperseded());
  }

  private stop(): void {
    this.worker?.terminate();
    this.worker = null;
  }
}

/** The page's runner: a module worker built by Vite. */
export function pageDtwRunner(): DtwRunner {
  return new DtwRunner(
    () => new Worker(new URL('./retimeDtw.worker.ts', import.meta.url), { type: 'module' }),
  );
}
