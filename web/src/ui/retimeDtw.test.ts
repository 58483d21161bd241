/**
 * The peak timeline's dtw method on a motion whose warp is known: a clip keyed in slow motion
 * (a swinging arm, 12 s at 30 fps) and the take of it at real speed with a drifting pace
 * (6 s at 60 Hz, sensor readings synthesised from the same arm). The warp dtw finds follows the
 * true one far closer than the uniform stretch, is no worse than the smooth warp through the
 * proposed pairs, and goes through a pin.
 */
import { describe, expect, it, vi } from 'vitest';
import { G_MPS2, pointAcceleration } from '../mocap/peaks';
import { quatToMatrix } from '../mocap/mat3';
import { pointsCurveG, sensorBoneRotations, sensorPoints, takeCurveG } from '../mocap/retimeCurves';
import { findCurvePeaks } from '../mocap/peaks';
import { proposeFor, timeMapOf } from '../session/retiming';
import { linearWarp } from '../mocap/warp';
import type { Frames } from '../session/framesBinary';
import { dtwKnotsFor, lowpassKeepingEnds, movingEnds } from './retimeDtw';
import {
  dtwRequest,
  DtwRunner,
  DtwSuperseded,
  DtwWorkerState,
  SETTLE_MS,
  type DtwKnots,
  type DtwReply,
  type DtwRequest,
} from './retimeDtwJob';

/**
 * A dedicated worker as the browser runs one, in-process: each message structured-cloned with
 * its buffers transferred (the sender's copies detached), answered later, one at a time and in
 * order, by the worker's own state (retimeDtw.worker.ts: DtwWorkerState, which keeps the frames
 * and points between jobs), `ms.first` after it came for its first job and `ms.then` for the
 * others (a job's time: a fresh worker's first runs on cold code); nothing computed or delivered
 * once terminated.
 */
class InProcessWorker {
  onmessage: ((event: MessageEvent<DtwReply>) => void) | null = null;
  onerror: ((event: ErrorEvent) => void) | null = null;
  terminated = false;
  requests: DtwRequest[] = [];
  answered: number[] = []; // the ids it answered
  private readonly state = new DtwWorkerState();
  constructor(private readonly ms = { first: 0, then: 0 }) {}
  postMessage(message: unknown, transfer: ArrayBuffer[]): void {
    const request = structuredClone(message, { transfer }) as DtwRequest;
    this.requests.push(request);
    setTimeout(
      () => {
        if (this.terminated) return;
        const reply = this.state.answer(request);
        this.answered.push(reply.id);
        this.onmessage?.({ data: reply } as MessageEvent<DtwReply>);
      },
      this.requests.length === 1 ? this.ms.first : this.ms.then,
    );
  }
  terminate(): void {
    this.terminated = true;
  }
}

type TimedPin = { take_t: number; source_t: number; pinned: boolean };

const SHAPE = { parents: [-1], lengthM: [0.6], offsetM: [0, 0, 0], rootM: [0, 0, 1] };
const theta = (u: number) =>
  0.9 * Math.sin((2 * Math.PI * u) / 4) + 0.35 * Math.sin((2 * Math.PI * u) / 1.3);
const warp = (t: number) => 2 * t + 0.6 * Math.sin((Math.PI * t) / 3); // take t -> clip s
const slope = (t: number) => 2 + 0.6 * (Math.PI / 3) * Math.cos((Math.PI * t) / 3);

function quats(angles: number[]): Float32Array {
  const q = new Float32Array(4 * angles.length);
  angles.forEach((a, f) => {
    q[4 * f + 1] = Math.sin(a / 2);
    q[4 * f + 3] = Math.cos(a / 2);
  });
  return q;
}

function median(x: number[]): number {
  const s = [...x].sort((a, b) => a - b);
  return s[s.length >> 1] as number;
}

function percentile95(x: number[]): number {
  const s = [...x].sort((a, b) => a - b);
  return s[Math.floor(0.95 * (s.length - 1))] as number;
}

describe('dtw on the peak timeline', () => {
  const fps = 30;
  const D = 12;
  const clipFrames = D * fps + 1;
  const points = sensorPoints(
    quats(Array.from({ length: clipFrames }, (_, f) => theta(f / fps))),
    clipFrames,
    SHAPE,
    [0],
  );
  const hz = 60;
  const n = 6 * hz + 1;
  const t = Float64Array.from({ length: n }, (_, i) => i / hz);
  const takePoints = sensorPoints(quats(Array.from(t, (x) => theta(warp(x)))), n, SHAPE, [0]);
  const acc = pointAcceleration(takePoints, hz);
  const columns = Array.from({ length: 15 }, () => new Float32Array(n));
  for (let i = 0; i < n; i++) {
    (columns[0] as Float32Array)[i] = (acc[3 * i] as number) / G_MPS2;
    (columns[1] as Float32Array)[i] = (acc[3 * i + 1] as number) / G_MPS2;
    (columns[2] as Float32Array)[i] = (acc[3 * i + 2] as number) / G_MPS2 + 1;
  }
  const frames: Frames = { n, t, columns, flags: new Uint8Array(n), calibrated: true };
  const inputs = {
    span: { startS: 0, endS: 6, durationS: D },
    points,
    K: 1,
    sensors: [0],
    clip: { fps },
  };
  /** ms on the take's clock, per take frame inside the motion (0.5 s from either end) */
  const errorsMs = (kt: number[], ks: number[]) =>
    Array.from(t)
      .filter((x) => x > 0.5 && x < 5.5)
      .map((x) => (1000 * Math.abs(linearWarp(kt, ks, x) - warp(x))) / slope(x));

  it('follows the true warp far closer than the uniform stretch', () => {
    const k = dtwKnotsFor(inputs, frames, []);
    expect(k).not.toBeNull();
    const got = errorsMs(k?.takeT ?? [], k?.sourceT ?? []);
    const uniform = errorsMs([0, 6], [0, D]);
    expect(median(uniform)).toBeGreaterThan(60);
    // from no pairs at all: uniform stretch 246 ms median -> 3.4 ms, p95 15 ms, now that the page
    // runs the command line's whole dtw (dtwSpan.ts: spans, still ends, starts, dtwPolish.ts;
    // the clip between keys by the CLI's spline, cubicSpline.ts); the plain DTW passes it ran
    // before gave 47 / 97 ms. (These frames carry no slot delay, which the page now allows for
    // as the command line does.)
    expect(median(got)).toBeLessThan(10);
    expect(percentile95(got)).toBeLessThan(30);
    expect(median(got)).toBeLessThan(median(uniform) / 4);
  });

  it('is no worse than the smooth warp through the pairs the page proposed', () => {
    const tc = takeCurveG(frames.columns, n, [0]);
    const cc = pointsCurveG(points, 1, fps);
    const tp = findCurvePeaks(tc, hz, t);
    const cp = findCurvePeaks(cc, fps);
    const span = inputs.span;
    const prop = proposeFor(tp, cp, span);
    const pairs = prop.map(([a, b]) => ({ take_t: a, source_t: b, pinned: false }));
    const sm = timeMapOf(pairs, 'smooth', span);
    const k = dtwKnotsFor(inputs, frames, pairs);
    expect(prop.length).toBeGreaterThanOrEqual(6);
    const smooth = median(errorsMs(sm.take_t, sm.source_t));
    expect(smooth).toBeLessThan(20);
    expect(median(errorsMs(k?.takeT ?? [], k?.sourceT ?? []))).toBeLessThanOrEqual(smooth + 1);
  });

  it('starts as accmocap retime does: the unpinned pairs shown do not change its warp', () => {
    // the command line pairs the peaks itself over the span it found (mocap/autoPairs.ts, the
    // twin of retime.auto_pairs_from, held by shared/vectors/mocap.auto_pairs); the page's own
    // proposals (made over the whole take, or thinned by hand) do not steer the dtw
    const tc = takeCurveG(frames.columns, n, [0]);
    const cc = pointsCurveG(points, 1, fps);
    const prop = proposeFor(findCurvePeaks(tc, hz, t), findCurvePeaks(cc, fps), inputs.span);
    const proposed = prop.map(([a, b]) => ({ take_t: a, source_t: b, pinned: false }));
    const wrong = proposed.map((p, i) => ({ ...p, source_t: p.source_t + (i % 2 ? 0.4 : -0.4) }));
    const none = dtwKnotsFor(inputs, frames, []);
    expect(dtwKnotsFor(inputs, frames, proposed)).toEqual(none);
    expect(dtwKnotsFor(inputs, frames, wrong.slice(1, -1))).toEqual(none);
    // a pin does steer it (a hard anchor), with the unpinned pairs still left out
    const pin = { take_t: 3, source_t: warp(3) + 0.05, pinned: true };
    const pinned = dtwKnotsFor(inputs, frames, [pin]);
    expect(pinned).not.toEqual(none);
    expect(
      dtwKnotsFor(inputs, frames, [...wrong.filter((p) => Math.abs(p.take_t - 3) > 0.2), pin]),
    ).toEqual(pinned);
  });

  it('goes through a pin exactly', () => {
    const pin = { take_t: 3, source_t: warp(3) + 0.05, pinned: true };
    const k = dtwKnotsFor(inputs, frames, [pin]);
    const kt = k?.takeT ?? [];
    const i = kt.indexOf(3);
    expect(i).toBeGreaterThan(0);
    expect(k?.sourceT[i]).toBeCloseTo(pin.source_t, 9);
  });

  const inProcess = (jobMs = { first: 0, then: 0 }) => {
    const spawned: InProcessWorker[] = [];
    const runner = new DtwRunner(
      () => {
        const w = new InProcessWorker(jobMs);
        spawned.push(w);
        return w as unknown as Worker;
      },
      { now: () => Date.now() }, // faked with the timers where a test fakes them
    );
    return { runner, spawned };
  };
  /** The job's answer carries this pin (the newest edit's), exactly. */
  const throughPin = (k: { takeT: number[]; sourceT: number[] } | null, pin: TimedPin) => {
    const i = k?.takeT.indexOf(pin.take_t) ?? -1;
    expect(i).toBeGreaterThan(0);
    expect(k?.sourceT[i]).toBeCloseTo(pin.source_t, 9);
  };

  it("off the main thread: the worker's knots equal the synchronous function's", async () => {
    const pin = { take_t: 3, source_t: warp(3) + 0.05, pinned: true };
    const sync = dtwKnotsFor(inputs, frames, [pin]);
    const { runner } = inProcess();
    const knots = await runner.run(inputs, frames, [pin]);
    expect(knots).not.toBeNull();
    expect(knots?.takeT).toEqual(sync?.takeT);
    expect(knots?.sourceT).toEqual(sync?.sourceT);
    // the page's arrays stay usable (copies are transferred, not the page's own)
    expect(frames.t.length).toBe(n);
    expect(points.length).toBeGreaterThan(0);
  });

  it('transfers its arrays: the posted copies detach, the reply is plain numbers', () => {
    const { request, transfer } = dtwRequest(7, inputs, frames, []);
    expect(transfer.length).toBe(1 + 2 + 15); // the points, t and flags, the 15 columns
    const cloned = structuredClone(request, { transfer });
    expect(request.frames?.t.length).toBe(0); // detached on the page's side
    const reply = new DtwWorkerState().answer(cloned);
    expect('knots' in reply && reply.knots?.takeT.length).toBeGreaterThan(10);
  });

  it('one worker for every edit: the take and the clip are sent once, each job is its span and pairs', async () => {
    const { runner, spawned } = inProcess();
    const pin = { take_t: 3, source_t: warp(3) + 0.05, pinned: true };
    await runner.run(inputs, frames, []);
    const k = await runner.run(inputs, frames, [pin]);
    const narrower = { ...inputs, span: { ...inputs.span, startS: 0.5 } };
    const k3 = await runner.run(narrower, frames, [pin]);
    expect(spawned.length).toBe(1);
    expect(spawned[0]?.terminated).toBe(false); // kept for the next edit
    const sent = spawned[0]?.requests ?? [];
    expect(sent.map((r) => Boolean(r.frames))).toEqual([true, false, false]);
    expect(sent.map((r) => Boolean(r.points))).toEqual([true, false, false]);
    expect(k?.sourceT[k.takeT.indexOf(3)]).toBeCloseTo(pin.source_t, 9);
    expect(k3?.takeT[0]).toBeGreaterThanOrEqual(0.5 - 1e-9); // the job's own span
    // other clip points (another sensor ride) go once more, to the same worker
    await runner.run({ ...inputs, points: Float64Array.from(points) }, frames, []);
    expect(sent.map((r) => Boolean(r.points))).toEqual([true, false, false, true]);
    expect(spawned.length).toBe(1);
    runner.dispose();
    expect(spawned[0]?.terminated).toBe(true);
  });

  it('a newer edit supersedes a running dtw: the stale one rejects and is never delivered', async () => {
    const { runner, spawned } = inProcess();
    const pin = { take_t: 3, source_t: warp(3) + 0.05, pinned: true };
    const stale = runner.run(inputs, frames, []); // posted: it runs
    const dropped = runner.run(inputs, frames, [{ ...pin, source_t: pin.source_t - 0.1 }]);
    const fresh = runner.run(inputs, frames, [pin]); // waits for the worker, replaces `dropped`
    await expect(stale).rejects.toBeInstanceOf(DtwSuperseded);
    await expect(dropped).rejects.toBeInstanceOf(DtwSuperseded);
    const k = await fresh;
    const i = k?.takeT.indexOf(3) ?? -1;
    expect(i).toBeGreaterThan(0);
    expect(k?.sourceT[i]).toBeCloseTo(pin.source_t, 9); // the newest edit's pin
    expect(spawned.length).toBe(1);
    // the job waiting was never posted: the running one and the newest, by their ids
    expect(spawned[0]?.requests.map((r) => r.id)).toEqual([1, 3]);
    const cancelled = runner.run(inputs, frames, []);
    runner.cancel();
    await expect(cancelled).rejects.toBeInstanceOf(DtwSuperseded);
  });
  const pin = { take_t: 3, source_t: warp(3) + 0.05, pinned: true };
  /** A runner that has timed a fresh worker's first job (3 s) and a kept worker's (2 s), of
   * both kinds (without pins, with a pin). */
  const timedRunner = async () => {
    const { runner, spawned } = inProcess({ first: 3000, then: 2000 });
    for (const [pairs, ms] of [
      [[], 3000],
      [[], 2000],
      [[pin], 2000],
    ] as const) {
      const job = runner.run(inputs, frames, pairs);
      await vi.advanceTimersByTimeAsync(ms);
      await job;
    }
    expect(runner.coldFactor()).toBe(1.5);
    expect(runner.freshExtraMs('pinned')).toBe(1000); // what a newer job loses in a fresh worker
    return { runner, spawned };
  };

  it('a stale job with long to run ends its worker: the newest runs in a fresh one, sent the take and the clip again', async () => {
    vi.useFakeTimers();
    try {
      const { runner, spawned } = await timedRunner();
      const stale = runner.run(inputs, frames, []); // a job of 2 s
      const staleDone = expect(stale).rejects.toBeInstanceOf(DtwSuperseded);
      await vi.advanceTimersByTimeAsync(40);
      const fresh = runner.run(inputs, frames, [pin]); // the newest edit, 40 ms into it
      await staleDone;
      await vi.advanceTimersByTimeAsync(SETTLE_MS - 1);
      expect(spawned.length).toBe(1); // the edits may go on: not judged yet, the newest waits
      await vi.advanceTimersByTimeAsync(1);
      // 1.88 s of the stale job left against a fresh worker's 1 s more: ended
      expect(spawned[0]?.terminated).toBe(true);
      expect(spawned.length).toBe(2);
      expect(spawned[1]?.requests.map((r) => [r.id, Boolean(r.frames), Boolean(r.points)])).toEqual(
        [[5, true, true]],
      );
      await vi.advanceTimersByTimeAsync(3000);
      throughPin(await fresh, pin);
      expect(spawned[0]?.answered).toEqual([1, 2, 3]); // the stale job (4) never answered
      expect(runner.counts).toEqual({ spawned: 2, restarted: 1, posted: 5 });
      // the next edit finds the fresh worker idle: kept, the take and the clip not sent again
      const next = runner.run(inputs, frames, [pin]);
      await vi.advanceTimersByTimeAsync(2000);
      throughPin(await next, pin);
      expect(spawned.length).toBe(2);
      expect(spawned[1]?.requests.map((r) => Boolean(r.frames))).toEqual([true, false]);
      runner.dispose();
    } finally {
      vi.useRealTimers();
    }
  });

  it('a stale job near its end is waited for: the one worker (and what it holds) kept', async () => {
    vi.useFakeTimers();
    try {
      const { runner, spawned } = await timedRunner();
      const stale = runner.run(inputs, frames, []);
      const staleDone = expect(stale).rejects.toBeInstanceOf(DtwSuperseded);
      await vi.advanceTimersByTimeAsync(1500);
      const fresh = runner.run(inputs, frames, [pin]); // 1.5 s into a 2 s job
      await staleDone;
      await vi.advanceTimersByTimeAsync(500); // the stale job answers (dropped), the newest goes
      expect(spawned[0]?.answered).toEqual([1, 2, 3, 4]);
      expect(spawned[0]?.requests.map((r) => [r.id, Boolean(r.frames)]).slice(3)).toEqual([
        [4, false],
        [5, false],
      ]);
      await vi.advanceTimersByTimeAsync(2000);
      throughPin(await fresh, pin);
      expect(runner.counts).toEqual({ spawned: 1, restarted: 0, posted: 5 });
      expect(spawned[0]?.terminated).toBe(false);
      runner.dispose();
    } finally {
      vi.useRealTimers();
    }
  });

  it('a burst of edits (a key held on a marker) ends the stale worker once, after the burst', async () => {
    vi.useFakeTimers();
    try {
      const { runner, spawned } = await timedRunner();
      const jobs: Promise<unknown>[] = [];
      for (let e = 0; e < 10; e++) {
        const p = runner.run(inputs, frames, [{ ...pin, source_t: pin.source_t + e / 30 }]);
        jobs.push(p.catch((error: unknown) => error));
        await vi.advanceTimersByTimeAsync(33); // key repeat
      }
      await vi.advanceTimersByTimeAsync(SETTLE_MS);
      expect(spawned.length).toBe(2);
      // the fresh worker was sent the newest edit only
      expect(spawned[1]?.requests.map((r) => r.id)).toEqual([13]);
      await vi.advanceTimersByTimeAsync(3000);
      const answers = await Promise.all(jobs);
      expect(answers.slice(0, 9).every((a) => a instanceof DtwSuperseded)).toBe(true);
      throughPin(answers[9] as DtwKnots, { ...pin, source_t: pin.source_t + 9 / 30 });
      expect(runner.counts.restarted).toBe(1);
      runner.dispose();
    } finally {
      vi.useRealTimers();
    }
  });

  it('the runner before (restart: false): the newest waits for the whole stale job', async () => {
    vi.useFakeTimers();
    try {
      const spawned: InProcessWorker[] = [];
      const runner = new DtwRunner(
        () => {
          const w = new InProcessWorker({ first: 2000, then: 2000 });
          spawned.push(w);
          return w as unknown as Worker;
        },
        { restart: false, now: () => Date.now() },
      );
      const stale = runner.run(inputs, frames, []);
      const staleDone = expect(stale).rejects.toBeInstanceOf(DtwSuperseded);
      await vi.advanceTimersByTimeAsync(40);
      const fresh = runner.run(inputs, frames, []);
      await staleDone;
      await vi.advanceTimersByTimeAsync(1900);
      expect(spawned[0]?.requests.length).toBe(1); // still waiting for the stale one
      await vi.advanceTimersByTimeAsync(100);
      expect(spawned[0]?.requests.length).toBe(2);
      await vi.advanceTimersByTimeAsync(2000);
      expect(await fresh).not.toBeNull();
      expect(runner.counts).toEqual({ spawned: 1, restarted: 0, posted: 2 });
      runner.dispose();
    } finally {
      vi.useRealTimers();
    }
  });

  describe("with the turn channels (the bones' orientations given)", () => {
    const rotations = sensorBoneRotations(
      quats(Array.from({ length: clipFrames }, (_, f) => theta(f / fps))),
      clipFrames,
      1,
      [0],
    );
    const takeQuat = quats(Array.from(t, (x) => theta(warp(x))));
    /** the take read by a sensor on the bone mounted at `mount` (sensor <- bone, row-major) */
    const mountedFrames = (mount: number[]): Frames => {
      const cols = Array.from({ length: 15 }, () => new Float32Array(n));
      const R = new Float64Array(9);
      for (let i = 0; i < n; i++) {
        quatToMatrix(takeQuat, 4 * i, R, 0);
        const g = [
          (acc[3 * i] as number) / G_MPS2,
          (acc[3 * i + 1] as number) / G_MPS2,
          (acc[3 * i + 2] as number) / G_MPS2 + 1,
        ];
        const bone = [0, 1, 2].map(
          (c) =>
            (R[c] as number) * (g[0] as number) +
            (R[3 + c] as number) * (g[1] as number) +
            (R[6 + c] as number) * (g[2] as number),
        );
        for (let c = 0; c < 3; c++) {
          (cols[c] as Float32Array)[i] =
            (mount[3 * c] as number) * (bone[0] as number) +
            (mount[3 * c + 1] as number) * (bone[1] as number) +
            (mount[3 * c + 2] as number) * (bone[2] as number);
        }
      }
      return { n, t, columns: cols, flags: new Uint8Array(n), calibrated: true };
    };
    const c = Math.cos(0.9);
    const s = Math.sin(0.9);
    const mountA = [1, 0, 0, 0, 1, 0, 0, 0, 1];
    const mountB = [c, 0, s, s * s, c, -s * c, -s * c, s, c * c]; // about y, then about x
    const withTurns = { ...inputs, rotations };

    it('the same warp whatever the mounting, and as close to the truth', () => {
      const a = dtwKnotsFor(withTurns, mountedFrames(mountA), []);
      const b = dtwKnotsFor(withTurns, mountedFrames(mountB), []);
      expect(a?.takeT.length).toBeGreaterThan(10);
      expect(b?.takeT).toEqual(a?.takeT);
      (b?.sourceT ?? []).forEach((x, i) => expect(x).toBeCloseTo(a?.sourceT[i] as number, 6));
      const got = errorsMs(a?.takeT ?? [], a?.sourceT ?? []);
      expect(median(got)).toBeLessThan(10);
      expect(percentile95(got)).toBeLessThan(30);
    });

    it("the worker gets the orientations with the points: its knots equal the synchronous function's", async () => {
      const mounted = mountedFrames(mountB);
      const sync = dtwKnotsFor(withTurns, mounted, []);
      const without = dtwKnotsFor(inputs, mounted, []);
      const { runner, spawned } = inProcess();
      const knots = await runner.run(withTurns, mounted, []);
      expect(spawned[0]?.requests[0]?.rotations?.length).toBe(rotations.length);
      expect(knots?.sourceT).toEqual(sync?.sourceT);
      expect(knots?.sourceT).not.toEqual(without?.sourceT); // the turn channels were compared
      runner.dispose();
    });
  });
});

describe('the clip as the page low-passes it (accmocap.retime twins)', () => {
  it('keeps a point moving at its first and last key (the plain filter stops it there)', () => {
    const x = Float64Array.from({ length: 90 }, (_, i) => (3 * i) / 89);
    const y = lowpassKeepingEnds(Float64Array.from(x), 3.75, 30);
    let worst = 0;
    for (let i = 1; i < 89; i++) {
      worst = Math.max(
        worst,
        Math.abs((y[i - 1] as number) - 2 * (y[i] as number) + (y[i + 1] as number)),
      );
    }
    expect(worst).toBeLessThan(1e-6);
    // as accmocap.retime.lowpass_keeping_ends on [0, 1, 4, 9, ...]: a curved track, same numbers
    const sq = Float64Array.from({ length: 40 }, (_, i) => (i * i) / 100);
    const out = lowpassKeepingEnds(sq, 3.0, 30);
    expect(out[0]).toBeCloseTo(-6.567909134071702e-7, 9);
    expect(out[39]).toBeCloseTo(15.209999994040452, 9);
  });

  it('says a clip moves at an end where its step there is half its median step or more', () => {
    // two points, 10 keys: moving at the start, held for the last two keys
    const K = 2;
    const F = 10;
    const points = new Float64Array(3 * K * F);
    for (let f = 0; f < F; f++) {
      for (let k = 0; k < K; k++) points[3 * (f * K + k)] = Math.min(f, F - 2) * (k + 1);
    }
    expect(movingEnds(points, K)).toEqual([true, false]);
  });
});
