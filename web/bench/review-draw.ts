/**
 * What the review page's WebGL draw costs, part by part (issue 15), in a real Chromium
 * (/usr/bin/chromium, headless, software WebGL) with the CPU throttled 4× at an iPad landscape
 * size: bundles bench/review-draw-page.ts and runs it for each configuration (browser-bench.ts).
 * It draws on the main thread (the bundle has no module URL for the render worker).
 *
 * The figure's rows use the merged Mannequin (14 draw calls); before this round it was 29 meshes
 * with MeshStandardMaterial, a lit floor disc and multisampling: 67-150 ms between frames.
 * REVIEW_DRAW_CONFIGS (JSON) replaces the configurations; REVIEW_DRAW_ARGS adds Chromium flags;
 * REVIEW_DRAW_GPU=1 composites on the GPU (SwiftShader) instead of --disable-gpu's software.
 *
 * Run from web/: `npx vite-node bench/review-draw.ts [--throttle 4]`. Writes a Markdown table
 * to ../bench/out/review_draw.md.
 */
import { fileURLToPath } from 'node:url';
import { build } from 'esbuild';
import { runBrowserBench } from './browser-bench';
import type { Config } from './review-draw-page';

const CONFIGS: Config[] = JSON.parse(process.env.REVIEW_DRAW_CONFIGS ?? 'null') ?? [
  { label: 'clear only (no draw call), multisampled', clearOnly: true },
  { label: 'grid (lines)', grid: true },
  { label: 'floor disc, lit (Standard, 4 lights), multisampled', floor: true, lights: true },
  { label: 'floor disc, unlit (Basic), multisampled', floor: true, floorMaterial: 'basic' },
  {
    label: 'figure, Standard + 4 lights, multisampled (the look before)',
    figures: 1,
    lights: true,
    material: 'standard',
  },
  {
    label: 'figure, Lambert + 4 lights, multisampled',
    figures: 1,
    lights: true,
    material: 'lambert',
  },
  { label: 'figure, matcap, multisampled', figures: 1 },
  { label: 'figure, matcap, no multisampling', figures: 1, antialias: false },
  { label: 'two figures, matcap, no multisampling', figures: 2, antialias: false },
  { label: 'shipped Viewport, adaptive resolution off', viewport: true, adaptive: false },
  { label: 'shipped Viewport, adaptive resolution on', viewport: true },
  {
    label: 'shipped Viewport in the render worker, adaptive off',
    viewport: true,
    worker: true,
    adaptive: false,
  },
  { label: 'shipped Viewport in the render worker, adaptive on', viewport: true, worker: true },
  {
    label: 'shipped Viewport in the render worker, adaptive on, worker emulated 4× slower',
    viewport: true,
    worker: true,
    workerThrottle: 4,
  },
];
const extra = (process.env.REVIEW_DRAW_ARGS ?? '').split(' ').filter(Boolean);
// the render worker as a classic script (the page starts it from a blob)
const workerBundle = await build({
  entryPoints: [fileURLToPath(new URL('../src/scene/render.worker.ts', import.meta.url))],
  bundle: true,
  write: false,
  format: 'iife',
  target: 'es2022',
});
const workerSource = workerBundle.outputFiles[0]?.text ?? '';
await runBrowserBench({
  entry: fileURLToPath(new URL('./review-draw-page.ts', import.meta.url)),
  body: '<div id="v" style="width:1180px;height:650px"></div>',
  out: 'review_draw',
  args: extra,
  gpu: process.env.REVIEW_DRAW_GPU === '1',
  prepare: (page) =>
    page.evaluate(
      ([c, w]) => {
        window.__configs = c;
        window.__workerSource = w;
      },
      [CONFIGS, workerSource] as const,
    ),
  head: (version, throttle) => [
    `Chromium ${version}, CPU throttled ${throttle}×, 1180×650 canvas, software WebGL (SwiftShader), ${process.env.REVIEW_DRAW_GPU === '1' ? 'GPU' : 'software'} compositing ${extra.join(' ')}`,
    '',
    '| scene | draw calls | triangles | rAF interval, median | JS in render(), median |',
    '| --- | --- | --- | --- | --- |',
  ],
});
