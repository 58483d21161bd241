/**
 * The cases the page's dtw benches time (retime-dtw.ts, retime-dtw-edits.ts): a swinging arm
 * keyed in slow motion (30 fps) and the take of it at real speed with a drifting pace (60 Hz,
 * readings synthesised from the same arm, in the sensor's frame: the bone's). The clip's bone
 * orientations go with it, as the page sends them (the turn channels beside |a| - 1).
 */
import { quatToMatrix } from '../src/mocap/mat3';
import { G_MPS2, pointAcceleration } from '../src/mocap/peaks';
import { sensorBoneRotations, sensorPoints } from '../src/mocap/retimeCurves';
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

/** The arm's case; with `stillS`, the take holds the first pose that long before the clip's
 * motion and the last one that long after it (so dtw's spans, clipped to the take, differ). */
export function armCase(takeS: number, sensors: number, stillS = 0): Case {
  const fps = 30;
  const hz = 60;
  const theta = (u: number, k: number) =>
    0.9 * Math.sin((2 * Math.PI * u) / (4 + 0.7 * k)) + 0.35 * Math.sin((2 * Math.PI * u) / 1.3);
  const moveS = takeS - 2 * stillS;
  const pace = (t: number) => 2 * t + 0.6 * Math.sin((Math.PI * t) / 3);
  const warp = (t: number) => pace(Math.min(Math.max(t - stillS, 0), moveS));
  const D = Math.floor(pace(moveS));
  const clipFrames = D * fps + 1;
  const n = takeS * hz + 1;
  const t = Float64Array.from({ length: n }, (_, i) => i / hz);
  const columns = Array.from({ length: 15 }, () => new Float32Array(n));
  const points = new Float64Array(3 * sensors * clipFrames);
  const rotations = new Float64Array(9 * sensors * clipFrames);
  const R = new Float64Array(9);
  for (let k = 0; k < sensors; k++) {
    const clipQuats = quats(Array.from({ length: clipFrames }, (_, f) => theta(f / fps, k)));
    const p = sensorPoints(clipQuats, clipFrames, SHAPE, [0]);
    const rot = sensorBoneRotations(clipQuats, clipFrames, 1, [0]);
    for (let f = 0; f < clipFrames; f++) {
      for (let c = 0; c < 3; c++) points[3 * (f * sensors + k) + c] = p[3 * f + c] as number;
      for (let c = 0; c < 9; c++) rotations[9 * (f * sensors + k) + c] = rot[9 * f + c] as number;
    }
    const takeQuats = quats(Array.from(t, (x) => theta(warp(x), k)));
    const take = sensorPoints(takeQuats, n, SHAPE, [0]);
    const acc = pointAcceleration(take, hz);
    for (let i = 0; i < n; i++) {
      // the specific force (a - g, in g) in the sensor's frame: R^T of the world's
      quatToMatrix(takeQuats, 4 * i, R, 0);
      const v = [
        (acc[3 * i] as number) / G_MPS2,
        (acc[3 * i + 1] as number) / G_MPS2,
        (acc[3 * i + 2] as number) / G_MPS2 + 1,
      ] as const;
      for (let c = 0; c < 3; c++)
        (columns[3 * k + c] as Float32Array)[i] =
          (R[c] as number) * v[0] + (R[3 + c] as number) * v[1] + (R[6 + c] as number) * v[2];
    }
  }
  return {
    name:
      `${takeS} s take, ${sensors} sensor${sensors > 1 ? 's' : ''}` +
      (stillS > 0 ? `, still ${stillS} s at each end` : ''),
    inputs: {
      span: { startS: 0, endS: takeS, durationS: D },
      points,
      K: sensors,
      sensors: Array.from({ length: sensors }, (_, k) => k),
      clip: { fps },
      rotations,
    },
    frames: { n, t, columns, flags: new Uint8Array(n), calibrated: true },
  };
}
