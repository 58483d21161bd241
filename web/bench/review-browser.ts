/**
 * The review page benchmark (issue 15) in a real Chromium (/usr/bin/chromium, headless, software
 * WebGL), with the CPU throttled 4× through the DevTools protocol (Emulation.setCPUThrottlingRate)
 * at an iPad landscape size: bundles bench/review-page.ts and runs it (browser-bench.ts). The
 * bundle has no module URL for a worker, so the player draws on the main thread here; the
 * browser test (tests/e2e/review-hour.spec.ts) measures the page as shipped, in its worker.
 *
 * Run from web/: `npx vite-node bench/review-browser.ts [--throttle 4]`. Writes a Markdown table
 * to ../bench/out/review_browser.md.
 */
import { fileURLToPath } from 'node:url';
import { runBrowserBench } from './browser-bench';

await runBrowserBench({
  entry: fileURLToPath(new URL('./review-page.ts', import.meta.url)),
  body:
    '<div id="v" style="width:1180px;height:650px"></div>' +
    '<canvas id="tl" style="width:1180px;height:64px;display:block"></canvas>',
  out: 'review_browser',
  head: (version, throttle) => [
    `Chromium ${version}, CPU throttled ${throttle}×, 1180×820, software WebGL (SwiftShader)`,
    '',
    '| what | figure |',
    '| --- | --- |',
  ],
});
