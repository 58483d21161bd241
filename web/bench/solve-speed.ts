/**
 * Benchmark (issue 6 targets): solving one hour of frames (216 000 at 60 Hz) and the per-frame
 * cost of playback, in the same JavaScript engine as Chromium (V8).
 *
 * Run from web/: `npx vite-node bench/solve-speed.ts`. Prints one line per figure. The same
 * solve in a real Chromium, with rendering: `npx vite-node bench/solve-browser.ts`.
 * Playback here is everything but the GPU: the playback clock, five twist tracks, the rig's pose
 * (quaternions, chain, three.js matrices); drawing is the GPU's and the browser's.
 */
import { Scene } from 'three';
import { TwistTrack } from '../src/mocap/twist';
import { Playback } from '../src/scene/Playback';
import { Rig } from '../src/scene/Rig';
import { benchSolve, hourOfFrames, median } from './solve-core';

const { t, columns } = hourOfFrames();
const { lines, solved } = benchSolve(columns);
for (const line of lines) console.log(line);

// playback of the hour: 10 000 displayed frames spread over it, at 1x with a random seek now and then
const rig = new Rig({
  names: ['torso', 'right_upper_arm', 'right_forearm', 'right_hand', 'left_upper_arm'],
  parents: [-1, 0, 1, 2, 0],
  lengthM: [0.5, 0.3, 0.27, 0.09, 0.3],
  offsetM: [0, 0, 0, 0, -0.18, 0, 0, 0, 0, 0, 0, 0, 0, 0.18, 0],
  rootM: [0, 0, 1],
});
const scene = new Scene();
scene.add(rig);
const tracks = Array.from(
  { length: 5 },
  (_, b) =>
    new TwistTrack(
      Array.from({ length: 400 }, (_, k) => ({ t_s: k * 9 + b, twist_rad: Math.sin(k + b) * 3 })),
    ),
);
const playback = new Playback(t);
playback.playing = true;
const twist = new Float64Array(5);
const perFrame: number[] = [];
for (let k = 0; k < 10_000; k++) {
  const t0 = performance.now();
  if (k % 500 === 0) playback.seek(((k * 7919) % 3600) as number);
  playback.tick(1 / 60);
  const f = playback.frame();
  const tAbs = playback.start + playback.time;
  for (let b = 0; b < 5; b++) twist[b] = (tracks[b] as TwistTrack).at(tAbs);
  rig.setPose(solved.quat, f, twist, (solved.reliability[f] ?? 1) >= 0.5);
  scene.updateMatrixWorld();
  perFrame.push(performance.now() - t0);
}
perFrame.sort((a, b) => a - b);
console.log(
  `playback of one hour, per displayed frame (clock, 5 twist tracks of 400 keys, rig pose, ` +
    `matrices): median ${(1000 * median(perFrame)).toFixed(1)} µs, ` +
    `99th percentile ${(1000 * (perFrame[Math.floor(0.99 * perFrame.length)] as number)).toFixed(1)} µs ` +
    `(budget at 60 fps: 16 667 µs)`,
);
console.log(
  `memory of the solved hour: ${((solved.quat.byteLength + solved.reliability.byteLength) / 1e6).toFixed(1)} MB`,
);
