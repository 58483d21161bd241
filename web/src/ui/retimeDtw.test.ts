/**
 * The peak timeline's dtw method on a motion whose warp is known: a clip keyed in slow motion
 * (a swinging arm, 12 s at 30 fps) and the take of it at real speed with a drifting pace
 * (6 s at 60 Hz, sensor readings synthesised from the same arm). The warp dtw finds follows the
 * true one far closer than the uniform stretch, is no worse than the smooth warp through the
 * proposed pairs, and goes through a pin.
 */
import { describe, expect, it } from 'vitest';
import { G_MPS2, pointAcceleration } from '../mocap/peaks';
import { quatToMatrix } from '../mocap/mat3';
import { pointsCurveG, sensorBoneRotations, sensorPoints, takeCurveG } from '../mocap/retimeCurves';
import { findCurvePeaks } from '../mocap/peaks';
import { proposeFor, timeMapOf } from '../session/retiming';
import { linearWarp } from '../mocap/warp';
import type { Frames } from '../session/framesBinary';
import { dtwKnotsFor } from './retimeDtw';
import {
  dtwRequest,
  DtwRunner,
  DtwSuperseded,
  DtwWorkerState,
  type DtwReply,
  type DtwRequest,
} from './retimeDtwJob';

/**
 * A dedicated worker as the browser runs one, in-process: each message structured-cloned with
 * its buffers transferred (the sender's copies detached), answered later, one at a time and in
 * order, by the worker's own state (retimeDtw.worker.ts: DtwWorkerState, which keeps the frames
 * and points between jobs); nothing delivered once terminated.
 */
class InProcessWorker {
  onmessage: ((event: MessageEvent<DtwReply>) => void) | null = null;
  onerror: ((event: ErrorEvent) => void) | null = null;
  terminated = false;
  requests: DtwRequest[] = [];
  private readonly state = new DtwWorkerState();
  postMessage(message: unknown, transfer: ArrayBuffer[]): void {
    const request = structuredClone(message, { transfer }) as DtwRequest;
    this.requests.push(request);
    setTimeout(() => {
      if (this.terminated) return;
      const reply = this.state.answer(request);
      this.onmessage?.({ data: reply } as MessageEvent<DtwReply>);
    }, 0);
  }
  terminate(): void {
    this.terminated = true;
  }
}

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

  it('is no worse than the smooth warp through the proposed pairs it starts from', () => {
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

  it('goes through a pin exactly', () => {
    const pin = { take_t: 3, source_t: warp(3) + 0.05, pinned: true };
    const k = dtwKnotsFor(inputs, frames, [pin]);
    const kt = k?.takeT ?? [];
    const i = kt.indexOf(3);
    expect(i).toBeGreaterThan(0);
    expect(k?.sourceT[i]).toBeCloseTo(pin.source_t, 9);
  });

  const inProcess = () => {
    const spawned: InProcessWorker[] = [];
    const runner = new DtwRunner(() => {
      const w = new InProcessWorker();
      spawned.push(w);
      return w as unknown as Worker;
    });
    return { runner, spawned };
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
