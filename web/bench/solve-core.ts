/**
 * The solve benchmark's body, shared by solve-speed.ts (Node, V8) and solve-browser.ts (a real
 * Chromium): one hour of synthetic frames (216 000 at 60 Hz, five sensors turning slowly),
 * solved by the batch solver, timed over runs.
 */
import { limbFromSensor } from '../src/mocap/mounting';
import { solveFrames, type Solved, type SolveBone } from '../src/mocap/solve';

export const N = 216_000; // one hour at 60 Hz
export const HZ = 60;

export function hourOfFrames(): { t: Float64Array; columns: Float32Array[] } {
  const t = new Float64Array(N);
  const columns = Array.from({ length: 15 }, () => new Float32Array(N));
  for (let i = 0; i < N; i++) {
    t[i] = i / HZ;
    for (let s = 0; s < 5; s++) {
      const a = 0.7 * Math.sin((2 * Math.PI * i) / (HZ * (3 + s))) + 0.05 * Math.sin(i * 0.37);
      const b = 0.5 * Math.cos((2 * Math.PI * i) / (HZ * (5 + s)));
      (columns[3 * s] as Float32Array)[i] = Math.sin(a) * Math.cos(b);
      (columns[3 * s + 1] as Float32Array)[i] = Math.sin(b);
      (columns[3 * s + 2] as Float32Array)[i] = -Math.cos(a) * Math.cos(b);
    }
  }
  return { t, columns };
}

export const BONES: SolveBone[] = Array.from({ length: 5 }, (_, s) => ({
  sensor: s,
  R_limb_from_sensor: limbFromSensor([0.1 * s, 0.2, -0.95], [0.97, 0.1, 0.05 * s]),
}));

export function median(xs: number[]): number {
  const s = [...xs].sort((a, b) => a - b);
  return s[Math.floor(s.length / 2)] as number;
}

/** Solve the hour `runs` times (after a warm-up) with and without smoothing; lines to print. */
export function benchSolve(columns: Float32Array[], runs = 5): { lines: string[]; solved: Solved } {
  const lines: string[] = [];
  let solved = solveFrames(columns, N, BONES, { cutoffHz: 6, frameHz: HZ });
  for (const [label, cutoffHz] of [
    ['no smoothing', null],
    ['zero-phase 6 Hz low-pass', 6],
  ] as const) {
    const ms: number[] = [];
    for (let k = 0; k < runs; k++) {
      const t0 = performance.now();
      solved = solveFrames(columns, N, BONES, { cutoffHz, frameHz: HZ });
      ms.push(performance.now() - t0);
    }
    lines.push(
      `solve ${N} frames x 5 bones, ${label}: median ${median(ms).toFixed(0)} ms ` +
        `(min ${Math.min(...ms).toFixed(0)}, max ${Math.max(...ms).toFixed(0)})`,
    );
  }
  return { lines, solved };
}
