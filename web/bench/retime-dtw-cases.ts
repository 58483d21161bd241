/**
 * The cases the page's dtw benches time (retime-dtw.ts, retime-dtw-edits.ts): a swinging arm
 * keyed in slow motion (30 fps) and the take of it at real speed with a drifting pace (60 Hz,
 * readings synthesised from the same arm).
 */
import { G_MPS2, pointAcceleration } from '../src/mocap/peaks';
import { sensorPoints } from '../src/mocap/retimeCurves';
import type { Frames } from '../src/session/framesBinary';
import type { DtwInputs } from '../src/ui/retimeDtw';

const SHAPE = { parents: [-1], lengthM: [0.6], offsetM: [0, 0, 0], rootM: [0, 0, 1] };

function quats(angles: number[]): Float32Array {
  const q = new Float32Array(4 * angles.length);
  angles.forEach((a, f) => {
    q[4 * f + 1] = Math.sin(a / 2);
    q[4 * f + 3] = Math.cos(a / 2);
  });
  return q;
}

export interface Case {
  name: string;
  inputs: DtwInputs;
  frames: Frames;
}

export function armCase(takeS: number, sensors: number): Case {
  const fps = 30;
  const hz = 60;
  const theta = (u: number, k: number) =>
    0.9 * Math.sin((2 * Math.PI * u) / (4 + 0.7 * k)) + 0.35 * Math.sin((2 * Math.PI * u) / 1.3);
  const warp = (t: number) => 2 * t + 0.6 * Math.sin((Math.PI * t) / 3);
  const D = Math.floor(warp(takeS));
  const clipFrames = D * fps + 1;
  const n = takeS * hz + 1;
  const t = Float64Array.from({ length: n }, (_, i) => i / hz);
  const columns = Array.from({ length: 15 }, () => new Float32Array(n));
  const points = new Float64Array(3 * sensors * clipFrames);
  for (let k = 0; k < sensors; k++) {
    const p = sensorPoints(
      quats(Array.from({ length: clipFrames }, (_, f) => theta(f / fps, k))),
      clipFrames,
      SHAPE,
      [0],
    );
    for (let f = 0; f < clipFrames; f++)
      for (let c = 0; c < 3; c++) points[3 * (f * sensors + k) + c] = p[3 * f + c] as number;
    const take = sensorPoints(quats(Array.from(t, (x) => theta(warp(x), k))), n, SHAPE, [0]);
    const acc = pointAcceleration(take, hz);
    for (let i = 0; i < n; i++) {
      (columns[3 * k] as Float32Array)[i] = (acc[3 * i] as number) / G_MPS2;
      (columns[3 * k + 1] as Float32Array)[i] = (acc[3 * i + 1] as number) / G_MPS2;
      (columns[3 * k + 2] as Float32Array)[i] = (acc[3 * i + 2] as number) / G_MPS2 + 1;
    }
  }
  return {
    name: `${takeS} s take, ${sensors} sensor${sensors > 1 ? 's' : ''}`,
    inputs: {
      span: { startS: 0, endS: takeS, durationS: D },
      points,
      K: sensors,
      sensors: Array.from({ length: sensors }, (_, k) => k),
      clip: { fps },
    },
    frames: { n, t, columns, flags: new Uint8Array(n), calibrated: true },
  };
}
