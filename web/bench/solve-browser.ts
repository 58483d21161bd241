/**
 * The solve and playback benchmark in a real Chromium (Debian's /usr/bin/chromium, headless,
 * software WebGL): bundles bench/solve-page.ts with esbuild and runs it in a page 1280x720.
 *
 * Run from web/: `npx vite-node bench/solve-browser.ts`.
 */
import { fileURLToPath } from 'node:url';
import { build } from 'esbuild';
import { chromium } from '@playwright/test';

const entry = fileURLToPath(new URL('./solve-page.ts', import.meta.url));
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
  const page = await browser.newPage({ viewport: { width: 1280, height: 800 } });
  await page.setContent(
    '<html><body style="margin:0"><div id="v" style="width:1280px;height:720px"></div>' +
      '<canvas id="tl" style="width:1280px;height:28px;display:block"></canvas></body></html>',
  );
  await page.addScriptTag({ content: bundle.outputFiles[0]?.text ?? '' });
  await page.waitForFunction(() => window.__bench?.done === true, undefined, { timeout: 120_000 });
  const result = await page.evaluate(() => window.__bench);
  console.log(`Chromium ${browser.version()}`);
  for (const line of result?.lines ?? []) console.log(line);
  if (result?.error) console.log(`error: ${result.error}`);
} finally {
  await browser.close();
}
