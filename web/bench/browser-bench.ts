/**
 * The harness the browser benchmarks share (review-browser.ts, review-draw.ts): bundle a bench
 * page with esbuild, open it in a real Chromium (/usr/bin/chromium, headless, software WebGL)
 * at an iPad landscape size with the CPU throttled through the DevTools protocol
 * (Emulation.setCPUThrottlingRate), wait for `window.__bench.done` and write its rows as a
 * Markdown table to ../bench/out/<name>.md.
 */
import { mkdirSync, writeFileSync } from 'node:fs';
import { fileURLToPath } from 'node:url';
import { build } from 'esbuild';
import { chromium, type Page } from '@playwright/test';

declare global {
  interface Window {
    __bench?: { lines: string[]; done: boolean; error?: string };
  }
}

export interface BrowserBench {
  /** The bench page's module (a path). */
  entry: string;
  /** The page's body before the bundle runs. */
  body: string;
  /** ../bench/out/<out>.md */
  out: string;
  /** Markdown lines before the table's rows (a title line, then the table's head). */
  head: (chromiumVersion: string, throttle: number) => string[];
  /** Chromium flags beyond the defaults (no sandbox, no GPU, no timer throttling). */
  args?: string[];
  /**
   * GPU compositing on SwiftShader (--use-angle=swiftshader --enable-unsafe-swiftshader)
   * instead of --disable-gpu's software compositing: closer to a tablet with a GPU.
   */
  gpu?: boolean;
  /** Anything to set on the page before the bundle runs (after the throttle). */
  prepare?: (page: Page) => Promise<void>;
}

/** The --throttle N argument (default 4). */
export function throttleArg(): number {
  const arg = process.argv.indexOf('--throttle');
  return arg > 0 ? Number(process.argv[arg + 1]) : 4;
}

export async function runBrowserBench(bench: BrowserBench): Promise<void> {
  const throttle = throttleArg();
  const bundle = await build({
    entryPoints: [bench.entry],
    bundle: true,
    write: false,
    format: 'iife',
    target: 'es2022',
  });
  const browser = await chromium.launch({
    executablePath: process.env.ACCMOCAP_CHROMIUM ?? '/usr/bin/chromium',
    args: [
      '--no-sandbox',
      ...(bench.gpu
        ? ['--use-angle=swiftshader', '--enable-unsafe-swiftshader']
        : ['--disable-gpu']),
      '--disable-background-timer-throttling',
      ...(bench.args ?? []),
    ],
  });
  try {
    const page = await browser.newPage({ viewport: { width: 1180, height: 820 } });
    const cdp = await page.context().newCDPSession(page);
    await page.setContent(`<html><body style="margin:0">${bench.body}</body></html>`);
    await cdp.send('Emulation.setCPUThrottlingRate', { rate: throttle });
    await bench.prepare?.(page);
    await page.addScriptTag({ content: bundle.outputFiles[0]?.text ?? '' });
    await page.waitForFunction(() => window.__bench?.done === true, undefined, {
      timeout: 300_000,
    });
    const result = await page.evaluate(() => window.__bench);
    const lines = [...bench.head(browser.version(), throttle), ...(result?.lines ?? [])];
    if (result?.error) lines.push(`error: ${result.error}`);
    const text = lines.join('\n');
    console.log(text);
    const outDir = fileURLToPath(new URL('../../bench/out/', import.meta.url));
    mkdirSync(outDir, { recursive: true });
    writeFileSync(`${outDir}${bench.out}.md`, text + '\n');
    if (result?.error) process.exitCode = 1;
  } finally {
    await browser.close();
  }
}
