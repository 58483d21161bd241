/**
 * In-page part of solve-browser.ts (bundled by esbuild, run in Chromium): the hour solved, then
 * played back with the real viewport (WebGL), rig, twist handles and timeline for 600 frames.
 * Results on window.__bench.
 */
import { TwistTrack } from '../src/mocap/twist';
import { Playback } from '../src/scene/Playback';
import { Rig } from '../src/scene/Rig';
import { Timeline } from '../src/scene/Timeline';
import { Viewport } from '../src/scene/Viewport';
import { animationFrames } from './animationFrames';
import { benchSolve, hourOfFrames, median } from './solve-core';

declare global {
  interface Window {
    __bench?: { lines: string[]; done: boolean; error?: string };
  }
}

async function main(): Promise<void> {
  const out: string[] = [];
  window.__bench = { lines: out, done: false };
  const { t, columns } = hourOfFrames();
  const { lines, solved } = benchSolve(columns);
  out.push(...lines);
  const host = document.getElementById('v') as HTMLDivElement;
  const canvas = document.getElementById('tl') as HTMLCanvasElement;
  const viewport = new Viewport(host, true);
  const rig = new Rig({
    names: ['torso', 'right_upper_arm', 'right_forearm', 'right_hand', 'left_upper_arm'],
    parents: [-1, 0, 1, 2, 0],
    lengthM: [0.5, 0.3, 0.27, 0.09, 0.3],
    offsetM: [0, 0, 0, 0, -0.18, 0, 0, 0, 0, 0, 0, 0, 0, 0.18, 0],
    rootM: [0, 0, 1],
  });
  viewport.setRig(rig);
  const t0 = performance.now();
  const timeline = new Timeline(canvas, t, solved.reliability, () => undefined);
  out.push(`timeline marks for the hour drawn once: ${(performance.now() - t0).toFixed(0)} ms`);
  const tracks = Array.from(
    { length: 5 },
    (_, b) =>
      new TwistTrack(
        Array.from({ length: 400 }, (_, k) => ({ t_s: k * 9 + b, twist_rad: Math.sin(k + b) })),
      ),
  );
  const playback = new Playback(t);
  playback.playing = true;
  playback.seek(1800);
  const twist = new Float64Array(5);
  const cpuNoGl: number[] = [];
  const { intervals, work: cpu } = await animationFrames(600, () => {
    const a = performance.now();
    playback.tick(1 / 60);
    const f = playback.frame();
    const tAbs = playback.start + playback.time;
    for (let b = 0; b < 5; b++) twist[b] = (tracks[b] as TwistTrack).at(tAbs);
    rig.setPose(solved.quat, f, twist, (solved.reliability[f] ?? 1) >= 0.5);
    viewport.updateHandles(twist);
    timeline.setTime(playback.time);
    timeline.draw();
    const b2 = performance.now();
    viewport.render();
    cpuNoGl.push(b2 - a);
  });
  cpu.sort((x, y) => x - y);
  out.push(
    `playback frame, page work without the WebGL draw (clock, twist, rig, handles, timeline): ` +
      `median ${(1000 * median(cpuNoGl)).toFixed(0)} µs`,
  );
  out.push(
    `playback frame including renderer.render (software WebGL here: SwiftShader): median ` +
      `${median(cpu).toFixed(2)} ms, 95th percentile ${(cpu[Math.floor(0.95 * cpu.length)] as number).toFixed(2)} ms`,
  );
  out.push(
    `requestAnimationFrame interval: median ${median(intervals.slice(10)).toFixed(1)} ms ` +
      `(${(1000 / median(intervals.slice(10))).toFixed(0)} fps)`,
  );
  viewport.dispose();
  timeline.dispose();
  window.__bench.done = true;
}

main().catch((e: unknown) => {
  window.__bench = { lines: [], done: true, error: String(e) };
});
