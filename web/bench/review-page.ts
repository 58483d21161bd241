/**
 * In-page part of review-browser.ts (bundled by esbuild, run in Chromium with the CPU throttled):
 * (1) first view of an hour-long take: the binary frames parsed, solved, the review player built
 * and its first frame drawn; (2) playback of the hour at 60 Hz with the mannequin, its per-limb
 * readings, the review timeline and 500 comment pins. Results on window.__bench.
 */
import { settleFrames, solveFrames, solveRangeInto } from '../src/mocap/solve';
import { ReviewPlayer } from '../src/scene/ReviewPlayer';
import { parseFrames } from '../src/session/framesBinary';
import { FIRST_FRAMES as FIRST } from '../src/session/progressiveFrames';
import { animationFrames } from './animationFrames';
import { BONES, HZ, N, hourOfFrames, median } from './solve-core';

declare global {
  interface Window {
    __bench?: { lines: string[]; done: boolean; error?: string };
  }
}

const SPEC = {
  names: ['torso', 'right_upper_arm', 'right_forearm', 'right_hand', 'left_upper_arm'],
  parents: [-1, 0, 1, 2, 0],
  lengthM: [0.5, 0.3, 0.27, 0.18, 0.3],
  offsetM: [0, 0, 0, 0, -0.18, 0, 0, 0, 0, 0, 0, 0, 0, 0.18, 0],
  rootM: [0, 0, 1],
};

/** The hour in the binary form of shared/frames-binary.md (what the server sends). */
function hourAsBinary(): ArrayBuffer {
  const { t, columns } = hourOfFrames();
  const C = 15;
  const pad = (8 - ((4 * N * C) % 8)) % 8;
  const buf = new ArrayBuffer(32 + 8 * N + 4 * N * C + pad + N);
  const dv = new DataView(buf);
  [65, 77, 70, 82].forEach((c, i) => dv.setUint8(i, c));
  dv.setUint16(4, 1, true);
  dv.setUint16(6, C, true);
  dv.setUint32(8, N, true);
  dv.setUint32(12, 32, true);
  dv.setUint32(16, 1, true);
  new Float64Array(buf, 32, N).set(t);
  columns.forEach((col, c) => new Float32Array(buf, 32 + 8 * N + 4 * N * c, N).set(col));
  return buf;
}

async function main(): Promise<void> {
  const out: string[] = [];
  window.__bench = { lines: out, done: false };
  const buf = hourAsBinary();
  const host = document.getElementById('v') as HTMLDivElement;
  const canvas = document.getElementById('tl') as HTMLCanvasElement;
  await new Promise((r) => setTimeout(r, 200));

  // (1) first view, as a view link loads it (session/progressiveFrames.ts): the first 640
  // frames solved into the whole take's arrays, the player built and its first frame drawn;
  // then the rest of the hour solved (behind the figure, in the page)
  const options = { cutoffHz: 6, frameHz: HZ };
  const a = performance.now();
  const frames = parseFrames(buf);
  const B = BONES.length;
  const solved = {
    n: frames.n,
    bones: B,
    quat: new Float32Array(4 * B * frames.n),
    reliability: new Float32Array(frames.n).fill(1),
  };
  solveRangeInto(frames.columns, FIRST, BONES, options, solved, 0, FIRST);
  const b = performance.now();
  const player = new ReviewPlayer(host, canvas, {
    t: frames.t,
    columns: frames.columns,
    solved,
    spec: SPEC,
    bones: BONES,
    loaded: FIRST,
  });
  player.setComments(Array.from({ length: 500 }, (_, k) => k * 7.2 + 1));
  player.update(0);
  await new Promise((r) => requestAnimationFrame(() => r(null)));
  const c = performance.now();
  solveRangeInto(
    frames.columns,
    frames.n,
    BONES,
    options,
    solved,
    FIRST - settleFrames(options),
    frames.n,
  );
  player.setLoaded(frames.n);
  const d = performance.now();
  const whole = solveFrames(frames.columns, frames.n, BONES, options);
  const e = performance.now();
  let worst = 0;
  for (let k = 0; k < whole.quat.length; k++)
    worst = Math.max(worst, Math.abs((whole.quat[k] as number) - (solved.quat[k] as number)));
  out.push(`| first view: parse, solve the first ${FIRST} frames | ${(b - a).toFixed(0)} ms |`);
  out.push(`| first view: player built, first frame drawn | ${(c - b).toFixed(0)} ms |`);
  out.push(`| **first view in all (without the download)** | **${(c - a).toFixed(0)} ms** |`);
  out.push(`| then the rest of the hour (${N - FIRST} frames) solved | ${(d - c).toFixed(0)} ms |`);
  out.push(
    `| (the hour solved whole: ${(e - d).toFixed(0)} ms; largest difference ${worst.toExponential(1)}) | |`,
  );

  // (2) playback, with the WebGL draw and without it (our JS apart from the rasteriser)
  const play = async (label: string) => {
    player.playback.seek(1800);
    player.playback.playing = true;
    const { intervals, work } = await animationFrames(300, (_k, now) => player.update(1 / 60, now));
    const sorted = [...work].sort((x, y) => x - y);
    const iv = intervals.slice(10);
    const late = iv.filter((x) => x > 1000 / 60 + 4).length;
    out.push(
      `| playback frame ${label}: median / 95th percentile | ${median(work).toFixed(2)} / ${(sorted[Math.floor(0.95 * sorted.length)] as number).toFixed(2)} ms |`,
    );
    out.push(
      `| requestAnimationFrame interval ${label}: median (fps) | ${median(iv).toFixed(1)} ms (${(1000 / median(iv)).toFixed(0)} fps); ${late} of ${iv.length} later than 20.7 ms |`,
    );
  };
  await play('(clock, mannequin, readings, timeline with 500 pins, WebGL draw)');
  player.renderScene = false;
  await play('without the WebGL draw');
  player.dispose();
  window.__bench.done = true;
}

main().catch((e: unknown) => {
  window.__bench = { lines: [], done: true, error: String(e) };
});
