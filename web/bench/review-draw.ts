/**
 * What the review page's WebGL draw costs, part by part (issue 15), in a real Chromium
 * (/usr/bin/chromium, headless, software WebGL) with the CPU throttled 4× at an iPad landscape
 * size: bundles bench/review-draw-page.ts with esbuild and runs it for each configuration.
 *
 * The figure's rows use the merged Mannequin (14 draw calls); before this round it was 29 meshes
 * with MeshStandardMaterial, a lit floor disc and multisampling: 67-150 ms between frames.
 * REVIEW_DRAW_CONFIGS (JSON) replaces the configurations; REVIEW_DRAW_ARGS adds Chromium flags.
 *
 * Run from web/: `npx vite-node bench/review-draw.ts [--throttle 4]`. Writes a Markdown table
 * to ../bench/out/review_draw.md.
 */
import { mkdirSync, writeFileSync } from 'node:fs';
import { fileURLToPath } from 'node:url';
import { build } from 'esbuild';
import { chromium } from '@playwright/test';
import type { Config } from './review-draw-page';

const arg = process.argv.indexOf('--throttle');
const throttle = arg > 0 ? Number(process.argv[arg + 1]) : 4;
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
];
const entry = fileURLToPath(new URL('./review-draw-page.ts', import.meta.url));
const bundle = await build({
  entryPoints: [entry],
  bundle: true,
  write: false,
  format: 'iife',
  target: 'es2022',
});
const extra = (process.env.REVIEW_DRAW_ARGS ?? '').split(' ').filter(Boolean);
const browser = await chromium.launch({
  executablePath: process.env.ACCMOCAP_CHROMIUM ?? '/usr/bin/chromium',
  args: ['--no-sandbox', '--disable-gpu', '--disable-background-timer-throttling', ...extra],
});
try {
  const page = await browser.newPage({ viewport: { width: 1180, height: 820 } });
  const cdp = await page.context().newCDPSession(page);
  await page.setContent(
    '<html><body style="margin:0"><div id="v" style="width:1180px;height:650px"></div></body></html>',
  );
  await cdp.send('Emulation.setCPUThrottlingRate', { rate: throttle });
  await page.evaluate((c) => {
    window.__configs = c;
  }, CONFIGS);
  await page.addScriptTag({ content: bundle.outputFiles[0]?.text ?? '' });
  await page.waitForFunction(() => window.__bench?.done === true, undefined, { timeout: 300_000 });
  const result = await page.evaluate(() => window.__bench);
  const lines = [
    `Chromium ${browser.version()}, CPU throttled ${throttle}×, 1180×650 canvas, software WebGL (SwiftShader) ${extra.join(' ')}`,
    '',
    '| scene | draw calls | triangles | rAF interval, median | JS in render(), median |',
    '| --- | --- | --- | --- | --- |',
    ...(result?.lines ?? []),
  ];
  if (result?.error) lines.push(`error: ${result.error}`);
  const text = lines.join('\n');
  console.log(text);
  const outDir = fileURLToPath(new URL('../../bench/out/', import.meta.url));
  mkdirSync(outDir, { recursive: true });
  writeFileSync(`${outDir}review_draw.md`, text + '\n');
  if (result?.error) process.exitCode = 1;
} finally {
  await browser.close();
}
