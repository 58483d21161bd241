/**
 * The review page benchmark (issue 15) in a real Chromium (/usr/bin/chromium, headless, software
 * WebGL), with the CPU throttled 4× through the DevTools protocol (Emulation.setCPUThrottlingRate)
 * at an iPad landscape size: bundles bench/review-page.ts with esbuild and runs it.
 *
 * Run from web/: `npx vite-node bench/review-browser.ts [--throttle 4]`. Writes a Markdown table
 * to ../bench/out/review_browser.md.
 */
import { mkdirSync, writeFileSync } from 'node:fs';
import { fileURLToPath } from 'node:url';
import { build } from 'esbuild';
import { chromium } from '@playwright/test';

const arg = process.argv.indexOf('--throttle');
const throttle = arg > 0 ? Number(process.argv[arg + 1]) : 4;
const entry = fileURLToPath(new URL('./review-page.ts', import.meta.url));
const bundle = await build({
  entryPoints: [entry],
  bundle: true,
  write: false,
  format: 'iife',
  target: 'es2022',
});
const browser = await chromium.launch({
  executablePath: process.env.ACCMOCAP_CHROMIUM ?? '/usr/bin/chromium',
  args: ['--no-sandbox', '--disable-gpu', '--disable-background-timer-throttling'],
});
try {
  const page = await browser.newPage({ viewport: { width: 1180, height: 820 } });
  const cdp = await page.context().newCDPSession(page);
  await page.setContent(
    '<html><body style="margin:0"><div id="v" style="width:1180px;height:650px"></div>' +
      '<canvas id="tl" style="width:1180px;height:64px;display:block"></canvas></body></html>',
  );
  await cdp.send('Emulation.setCPUThrottlingRate', { rate: throttle });
  await page.addScriptTag({ content: bundle.outputFiles[0]?.text ?? '' });
  await page.waitForFunction(() => window.__bench?.done === true, undefined, { timeout: 300_000 });
  const result = await page.evaluate(() => window.__bench);
  const lines = [
    `Chromium ${browser.version()}, CPU throttled ${throttle}×, 1180×820, software WebGL (SwiftShader)`,
    '',
    '| what | figure |',
    '| --- | --- |',
    ...(result?.lines ?? []),
  ];
  if (result?.error) lines.push(`error: ${result.error}`);
  const text = lines.join('\n');
  console.log(text);
  const outDir = fileURLToPath(new URL('../../bench/out/', import.meta.url));
  mkdirSync(outDir, { recursive: true });
  writeFileSync(`${outDir}review_browser.md`, text + '\n');
  if (result?.error) process.exitCode = 1;
} finally {
  await browser.close();
}
