/**
 * Browser tests in a real Chromium (DESIGN.md section 4): Debian's /usr/bin/chromium, driven by
 * Playwright (its own browser download cannot work here). The config starts `accmocap serve`
 * itself, on its own port and an empty data folder, serving the built web/dist.
 *
 * Run from the repository root: `npx playwright test -c tests/e2e/playwright.config.ts`
 * (`make test-e2e` builds web/dist first). ACCMOCAP_E2E_PORT overrides the port.
 */
import { mkdtempSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join, resolve } from 'node:path';
import { defineConfig, devices } from '@playwright/test';

const repoRoot = resolve(__dirname, '..', '..');
const port = Number(process.env.ACCMOCAP_E2E_PORT ?? 8765);
const baseURL = `http://127.0.0.1:${port}`;

// The config is loaded by the runner and again by every worker; workers inherit the runner's
// environment, so the data folder is made once.
process.env.ACCMOCAP_E2E_DATA ??= mkdtempSync(join(tmpdir(), 'accmocap-e2e-'));
const dataDir = process.env.ACCMOCAP_E2E_DATA;

/** Chromium flags: we run as root (no sandbox), headless without a GPU, on a closed network. */
export const CHROMIUM_ARGS = [
  '--no-sandbox',
  '--disable-gpu',
  '--disable-quic',
  '--no-first-run',
  '--disable-background-networking',
  '--disable-component-update',
  '--disable-sync',
];

export default defineConfig({
  testDir: '.',
  testMatch: '*.spec.ts',
  globalTeardown: './global-teardown.ts',
  outputDir: join(repoRoot, 'test-results'),
  fullyParallel: true,
  forbidOnly: Boolean(process.env.CI),
  retries: 0,
  // one browser at a time: the capture tests play real-time audio through Chromium's fake
  // device, which repeats or drops buffers when two browsers and the server share 2 cores
  workers: 1,
  timeout: 30_000,
  reporter: 'list',
  use: {
    baseURL,
    headless: true,
    // a failed test keeps its trace (DOM snapshots, network, console) but no screencast: the
    // screencast asks the compositor for a copy of every frame (a second render pass, a readback
    // and a JPEG encode), which took the CPU the capture and review tests measure
    trace: { mode: 'retain-on-failure', screenshots: false },
    launchOptions: {
      executablePath: process.env.ACCMOCAP_CHROMIUM ?? '/usr/bin/chromium',
      args: CHROMIUM_ARGS,
    },
  },
  projects: [{ name: 'chromium', use: { ...devices['Desktop Chrome'] } }],
  webServer: {
    command: `.venv/bin/accmocap serve --host 127.0.0.1 --port ${port} --data ${dataDir}`,
    cwd: repoRoot,
    url: `${baseURL}/api/health`,
    reuseExistingServer: false,
    timeout: 60_000,
    stdout: 'ignore',
    stderr: 'pipe',
  },
});
