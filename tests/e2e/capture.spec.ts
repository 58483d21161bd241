/**
 * Live capture end to end (issue 5, item 6): Chromium's fake audio device plays a simulator
 * WAV into getUserMedia (DESIGN.md section 4); the page locks on it, streams the take to the
 * server while it records, and the server decodes it to the frames of the file itself.
 *
 * Not bit-equal: the browser resamples the file to the context's rate and the take is 16-bit,
 * and it starts wherever the fake device was when capture began. So the test compares what a
 * static pose means: the mean level of every still stretch of the take against the mean level
 * of the still segment of the original (decoded by `accmocap decode`) it belongs to.
 */
import { execFileSync } from 'node:child_process';
import { mkdirSync, readFileSync, rmSync, rmdirSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join, resolve } from 'node:path';
import { expect, test, type APIRequestContext, type Page } from '@playwright/test';
import { workspaceOf } from './workspace';
import { CHROMIUM_ARGS } from './playwright.config';

const repoRoot = resolve(__dirname, '..', '..');
const accmocap = join(repoRoot, '.venv/bin/accmocap');
// Made once by the runner (which loads this file first) and inherited by the workers; each
// worker makes its files in a folder of its own (a worker starts Chromium with their paths).
// Only a name here: the folders are made by the workers that use them.
process.env.ACCMOCAP_E2E_CAPTURE ??= join(
  tmpdir(),
  `accmocap-e2e-capture-${process.pid}-${Date.now().toString(36)}`,
);
const workDir = join(
  process.env.ACCMOCAP_E2E_CAPTURE,
  `worker-${process.env.TEST_WORKER_INDEX ?? 'runner'}`,
);
if (process.env.TEST_WORKER_INDEX !== undefined) mkdirSync(workDir, { recursive: true });
const wavPath = join(workDir, 'static_laptop_44k.wav');
const monoPath = join(workDir, 'mono.wav');

const FILE_SECONDS = 20; // the fake device loops the file; no take here reaches its end
const CAPTURE_SECONDS = 6; // well inside the file, so the take holds no loop seam
// Full-scale units: the board's 0.66 V/g at the simulator's 0.3 FS/V is ~0.2 FS per g, so
// 0.002 FS is ~0.01 g, about 0.6 degrees of inclination; resampling and 16 bits stay well
// inside it, while the closest other pose of the file is more than 0.05 FS away.
const STILL_LEVEL_TOLERANCE_FS = 0.002;
// The live frames against the server's frames of the same take: the server reads the 16-bit
// file, the page decoded the float samples, so they differ by a fraction of one 16-bit step
// (3.1e-5 FS; measured 8e-6). 1e-4 FS is ~0.0005 g, 0.03 degrees.
const LIVE_VS_SERVER_TOLERANCE_FS = 1e-4;

/** Chromium whose fake audio input plays `wav` (DESIGN.md section 4). */
function fakeAudioInput(wav: string) {
  return {
    launchOptions: {
      executablePath: process.env.ACCMOCAP_CHROMIUM ?? '/usr/bin/chromium',
      args: [
        ...CHROMIUM_ARGS,
        '--use-fake-ui-for-media-stream',
        '--use-fake-device-for-media-stream',
        `--use-file-for-fake-audio-capture=${wav}`,
        '--autoplay-policy=no-user-gesture-required',
      ],
    },
  };
}

test.use(fakeAudioInput(wavPath));

interface Report {
  cycle_hz: number;
  duration_s: number;
  gaps: { t_s: number; missing_s: number; missing_cycles: number }[];
}

interface Frames {
  t: number[];
  values: number[][]; // per frame, the 15 values
  flags: number[];
}

function parseFramesCsv(text: string): Frames {
  const [head, ...lines] = text.trim().split('\n');
  const cols = (head ?? '').split(',');
  const ti = cols.indexOf('t');
  const fi = cols.indexOf('flags');
  const vi = cols.map((c, i) => (/^s\d[xyz]$/.test(c) ? i : -1)).filter((i) => i >= 0);
  expect(vi).toHaveLength(15);
  const out: Frames = { t: [], values: [], flags: [] };
  for (const line of lines) {
    const cells = line.split(',').map(Number);
    out.t.push(cells[ti] ?? NaN);
    out.flags.push(cells[fi] ?? NaN);
    out.values.push(vi.map((i) => cells[i] ?? NaN));
  }
  return out;
}

const mean = (rows: number[][]) =>
  (rows[0] ?? []).map((_, c) => rows.reduce((s, r) => s + (r[c] ?? 0), 0) / rows.length);
const distance = (a: number[], b: number[]) =>
  Math.max(...a.map((x, i) => Math.abs(x - (b[i] ?? NaN))));

/** Runs of frames where no value moves more than `stepFs` from one frame to the next. */
function stillRuns(frames: Frames, minFrames: number, stepFs = 0.003): number[][][] {
  const runs: number[][][] = [];
  let run: number[][] = [];
  for (let i = 0; i < frames.values.length; i++) {
    const v = frames.values[i] as number[];
    const prev = frames.values[i - 1];
    const still = frames.flags[i] === 0 && prev !== undefined && distance(v, prev) < stepFs;
    if (still) run.push(v);
    else {
      if (run.length >= minFrames) runs.push(run);
      run = [];
    }
  }
  if (run.length >= minFrames) runs.push(run);
  // Leave the edges of each run out: the decoder's anti-aliasing and coupling settle there.
  return runs.map((r) => r.slice(5, -5));
}

// One worker runs this file in order: the takes share the fake device's file, and two live
// takes at once on 2 cores would measure the machine, not the app.
test.describe.configure({ mode: 'default' });

async function capturedSeconds(page: Page): Promise<number> {
  return parseFloat((await page.getByTestId('captured-seconds').textContent()) ?? '0');
}

async function captureUntil(page: Page, seconds: number): Promise<void> {
  await expect
    .poll(() => capturedSeconds(page), { timeout: 60_000 })
    .toBeGreaterThanOrEqual(seconds);
}

async function startAndLock(page: Page): Promise<string> {
  await page.goto('/capture');
  await page.getByRole('button', { name: 'Start capture' }).click();
  const status = page.getByRole('status');
  await expect(status).toHaveText(/^Locked · /, { timeout: 30_000 });
  return (await status.textContent()) ?? '';
}

async function stopAndDecode(page: Page): Promise<string> {
  await page.getByRole('button', { name: 'Stop capture' }).click();
  await expect(page.getByTestId('capture-decode')).toHaveText('decoded', {
    timeout: 60_000,
  });
  const id = (await page.getByTestId('capture-result').getByRole('link').textContent()) ?? '';
  expect(id).not.toBe('');
  return id;
}

interface Recording {
  sample_rate_hz: number;
  duration_s: number;
  frame_count: number;
  report: Record<string, unknown>;
}

/** The take's audio on the server: the streaming WAV, stereo 16-bit at the context's rate. */
async function takeAudio(request: APIRequestContext, ws: string, id: string) {
  const audio = await request.get(`${ws}/recordings/${id}/audio`);
  expect(audio.ok()).toBe(true);
  const wav = await audio.body();
  expect(wav.subarray(0, 4).toString('latin1')).toBe('RIFF');
  expect([wav.readUInt16LE(22), wav.readUInt16LE(34)]).toEqual([2, 16]);
  const rateHz = wav.readUInt32LE(24);
  const info = (await (await request.get(`${ws}/recordings/${id}`)).json()) as Recording;
  expect(info.sample_rate_hz).toBe(rateHz);
  const durationS = (wav.length - 44) / 4 / rateHz;
  expect(Math.abs(info.duration_s - durationS)).toBeLessThan(0.01);
  return { durationS, info };
}

/**
 * One frame per board cycle of the captured audio, from the first frame on: a lost or
 * doubled upload chunk (0.5 s of PCM) would be ~29 frames off. The decoder starts a take that
 * begins mid-cycle a few cycles late (coupling and references settle, DESIGN.md section 1),
 * and makes no frame of the cycles a glitch broke: on this shared 2-core machine Chromium's
 * capture may repeat or drop a 10 ms buffer now and then, and the report says so.
 */
function expectFrameCount(live: Frames, durationS: number, info: Recording, cycleHz: number) {
  const report = info.report as unknown as Report & { first_frame_s: number };
  expect(report.first_frame_s).toBeLessThan(0.2);
  const brokenCycles = report.gaps.reduce((n, g) => n + g.missing_cycles, 0);
  expect(report.gaps.length).toBeLessThanOrEqual(3);
  // a glitch of Chromium's fake capture breaks a cycle or two; the smallest unit the upload could
  // lose or double is a 0.5 s PCM chunk, one gap of ~29 cycles, which the count alone would let by
  for (const g of report.gaps) expect(g.missing_cycles).toBeLessThanOrEqual(3);
  const expected = (durationS - report.first_frame_s) * cycleHz - brokenCycles;
  test.info().annotations.push({
    type: 'frames',
    description:
      `${live.t.length} decoded, ${expected.toFixed(1)} expected for ${durationS.toFixed(3)} s ` +
      `(${report.gaps.length} capture glitches, ${brokenCycles} cycles)`,
  });
  expect(Math.abs(live.t.length - expected)).toBeLessThanOrEqual(2);
  expect(info.frame_count).toBe(live.t.length);
}

async function takeFrames(request: APIRequestContext, ws: string, id: string): Promise<Frames> {
  const csv = await request.get(`${ws}/recordings/${id}/frames.csv`);
  expect(csv.ok()).toBe(true);
  return parseFramesCsv(await csv.text());
}

test.beforeAll(() => {
  execFileSync(accmocap, [
    'simulate',
    '--motion',
    'static',
    '--profile',
    'laptop',
    '--duration',
    String(FILE_SECONDS),
    '-o',
    wavPath,
    '--truth',
    join(workDir, 'truth.csv'),
  ]);
  execFileSync(accmocap, [
    'decode',
    wavPath,
    '-o',
    join(workDir, 'frames.csv'),
    '--report',
    join(workDir, 'report.json'),
    '--quiet',
  ]);
});

test.afterAll(() => {
  rmSync(workDir, { recursive: true, force: true });
  try {
    rmdirSync(join(workDir, '..')); // the last worker out removes the folder
  } catch {
    /* another worker still has files there */
  }
});

const readOriginal = () => ({
  frames: parseFramesCsv(readFileSync(join(workDir, 'frames.csv'), 'utf8')),
  report: JSON.parse(readFileSync(join(workDir, 'report.json'), 'utf8')) as Report,
  truth: JSON.parse(readFileSync(join(workDir, 'truth.json'), 'utf8')) as {
    segments: { kind: string; t0_s: number; t1_s: number }[];
  },
});

test('a live take locks, uploads as it records, and decodes to the frames of the file', async ({
  page,
  request,
}) => {
  test.setTimeout(120_000);
  const { frames: original, report, truth } = readOriginal();

  const locked = await startAndLock(page);
  expect(locked).toMatch(/^Locked · \d+\.\d Hz · \d+(\.\d+)? kHz · 2 channels$/);
  const shownHz = Number(/Locked · ([\d.]+) Hz/.exec(locked)?.[1]);
  expect(Math.abs(shownHz - report.cycle_hz)).toBeLessThan(0.5);

  // Frames keep arriving while capturing; the page measures how late.
  await captureUntil(page, CAPTURE_SECONDS);
  expect(Number(await page.getByTestId('frame-count').textContent())).toBeGreaterThan(60);
  await expect(page.getByRole('meter', { name: 'L (data) peak level' })).toHaveAttribute(
    'aria-valuetext',
    /^-?\d+\.\d dBFS$/,
  );
  const latency = page.getByTestId('frame-latency');
  // measured over the live messages (not the lock's backlog), and there are enough of them
  expect(Number(await latency.getAttribute('data-count'))).toBeGreaterThan(50);
  const lat: Record<string, number> = {};
  for (const part of ['quantum', 'queue', 'delivery', 'total']) {
    for (const stat of ['median', 'p95', 'max']) {
      lat[`${part}-${stat}`] = Number(await latency.getAttribute(`data-${part}-${stat}-ms`));
    }
  }
  test.info().annotations.push({
    type: 'frame latency (ms)',
    description: JSON.stringify(lat),
  });
  // The decoder's own share, exact on the audio clock: a frame leaves within about one render
  // quantum (2.9 ms at 44.1 kHz) of its cycle's end, plus the settled part of the next slot.
  expect(lat['quantum-median']).toBeLessThan(8);
  // ... and then one message: the demultiplexer runs in the worklet, which posts to the page
  // directly (issue 9 item 7). Measured 0.65 ms median (p95 9.6 ms) on the shared 2-core machine
  // at a load of 10, where the page's own thread (drawing, the upload) decides it; a frame stuck
  // behind anything else would be tens of ms. The queue column between the two is the
  // browser's (captureSession.ts: FrameLatency), so it is reported, not bounded.
  expect(lat['delivery-median']).toBeLessThan(4);
  // Already on the server while still recording: the upload is progressive.
  await expect(page.getByTestId('capture-upload')).toContainText(/Upload: [1-9][\d.]* s of/);

  const id = await stopAndDecode(page);
  const liveFrames = await page.evaluate(() =>
    (
      window as unknown as {
        __accmocapCapture?: {
          liveFrames(): { t: number[]; values: number[][]; capacity: number };
        };
      }
    ).__accmocapCapture?.liveFrames(),
  );

  // The recordings list shows it, decoded, with its frames.
  await page
    .getByRole('navigation', { name: 'Main' })
    .getByRole('link', { name: 'Recordings' })
    .click();
  const row = page.locator(`tr[data-recording-id="${id}"]`);
  await expect(row.getByTestId('recording-status')).toHaveText('decoded');
  await expect(row.getByRole('link', { name: 'frames.csv' })).toBeVisible();

  const { durationS, info } = await takeAudio(request, await workspaceOf(page), id);
  expect(durationS).toBeGreaterThanOrEqual(CAPTURE_SECONDS - 0.5);
  const live = await takeFrames(request, await workspaceOf(page), id);
  expectFrameCount(live, durationS, info, report.cycle_hz);

  // The frames the page had live are the server's frames of the take: the same decoder in
  // TypeScript (the shared vectors hold the twins together), here on the float samples with a
  // 3 s analysis window, there on the uploaded 16-bit file.
  expect(liveFrames?.t.length).toBeGreaterThan(200);
  let matched = 0;
  let worstFs = 0;
  let j = 0;
  for (let i = 0; i < (liveFrames?.t.length ?? 0); i++) {
    const t = liveFrames?.t[i] ?? NaN;
    while (j < live.t.length - 1 && (live.t[j] ?? 0) < t - 0.25 / report.cycle_hz) j++;
    if (Math.abs((live.t[j] ?? NaN) - t) > 0.25 / report.cycle_hz) continue;
    matched++;
    const row = live.values[j] ?? [];
    for (let c = 0; c < 15; c++) {
      worstFs = Math.max(worstFs, Math.abs((liveFrames?.values[c]?.[i] ?? NaN) - (row[c] ?? NaN)));
    }
  }
  test.info().annotations.push({
    type: 'live vs server frames',
    description: `${matched} of ${liveFrames?.t.length} matched by time, worst value difference ${worstFs.toExponential(2)} FS`,
  });
  expect(matched).toBe(liveFrames?.t.length);
  // The page saw every frame the server made (the newest of them, if the take outgrew its window).
  expect(liveFrames?.t.length).toBe(Math.min(live.t.length, liveFrames?.capacity ?? 0));
  expect(liveFrames?.t.at(-1)).toBeCloseTo(live.t.at(-1) ?? NaN, 4);
  expect(worstFs).toBeLessThan(LIVE_VS_SERVER_TOLERANCE_FS);

  // Still segments of the original, from the simulator's truth: their mean levels.
  const cycleS = 1 / report.cycle_hz;
  const poses = truth.segments
    .filter((s) => s.kind === 'still' && s.t1_s - s.t0_s > 0.5)
    .map((s) => {
      const rows = original.values.filter(
        (_, i) =>
          (original.t[i] ?? 0) > s.t0_s + 0.1 && (original.t[i] ?? 0) + cycleS < s.t1_s - 0.1,
      );
      return mean(rows);
    });
  expect(poses.length).toBeGreaterThanOrEqual(3);

  // Every still stretch of the take is one of those poses, to the tolerance.
  const runs = stillRuns(live, 30);
  expect(runs.length).toBeGreaterThanOrEqual(2);
  const errors: number[] = [];
  for (const run of runs) {
    const level = mean(run);
    const d = poses.map((p) => distance(level, p)).sort((a, b) => a - b);
    errors.push(d[0] ?? Infinity);
    expect(d[1] ?? Infinity).toBeGreaterThan(10 * STILL_LEVEL_TOLERANCE_FS); // unambiguous
  }
  test.info().annotations.push({
    type: 'still level error',
    description: `${errors.map((e) => e.toFixed(5)).join(', ')} FS (tolerance ${STILL_LEVEL_TOLERANCE_FS})`,
  });
  expect(Math.max(...errors)).toBeLessThan(STILL_LEVEL_TOLERANCE_FS);
});

test('the server out of reach for seconds mid-take loses no audio', async ({ page, request }) => {
  test.setTimeout(120_000);
  const { report } = readOriginal();
  await startAndLock(page);
  await captureUntil(page, 4);
  // Lost Wi-Fi: every upload request fails for a while.
  const outage = async (route: import('@playwright/test').Route) =>
    route.abort('internetdisconnected');
  await page.route('**/uploads/**', outage);
  await expect(page.getByTestId('capture-upload')).toContainText('upload interrupted', {
    timeout: 30_000,
  });
  const cutAt = await capturedSeconds(page);
  await captureUntil(page, cutAt + 3);
  await page.unroute('**/uploads/**', outage);
  await expect(page.getByTestId('capture-upload')).not.toContainText('interrupted', {
    timeout: 30_000,
  });
  const stoppedAt = await capturedSeconds(page);
  const id = await stopAndDecode(page);

  const { durationS, info } = await takeAudio(request, await workspaceOf(page), id);
  // All of it: the take is as long as the page captured (its counter lags by <= 0.1 s).
  expect(durationS).toBeGreaterThanOrEqual(stoppedAt - 0.05);
  expect(durationS).toBeLessThan(stoppedAt + 1);
  expectFrameCount(
    await takeFrames(request, await workspaceOf(page), id),
    durationS,
    info,
    report.cycle_hz,
  );
});

test('a tab closed mid-take leaves what it sent on the server, and the next visit finishes it', async ({
  context,
  request,
}) => {
  test.setTimeout(120_000);
  const first = await context.newPage();
  await startAndLock(first);
  await captureUntil(first, 6);
  // Wait until some seconds are safely on the server, then close the tab without stopping.
  await expect(first.getByTestId('capture-upload')).toContainText(/Upload: [2-9][\d.]* s of/);
  const sentText = (await first.getByTestId('capture-upload').textContent()) ?? '';
  const sentS = Number(/Upload: ([\d.]+) s of/.exec(sentText)?.[1]);
  await first.close();

  const next = await context.newPage();
  await next.goto('/capture');
  await expect(next.getByText('Takes a closed tab left unfinished')).toBeVisible();
  await next.getByRole('button', { name: 'Finish it' }).click();
  await expect(next.getByTestId('capture-decode')).toHaveText('decoded', {
    timeout: 60_000,
  });
  const id = (await next.getByTestId('capture-result').getByRole('link').textContent()) ?? '';
  const { durationS } = await takeAudio(request, await workspaceOf(next), id);
  // At least what the page had seen acknowledged; at most one more chunk (2 s) got through.
  expect(durationS).toBeGreaterThanOrEqual(sentS - 0.01);
  expect(durationS).toBeLessThan(sentS + 2.6);
  await expect(next.getByText('Takes a closed tab left unfinished')).toHaveCount(0);
});

test('a mono input is named as such, with what to do', async ({ playwright, baseURL }) => {
  test.setTimeout(60_000);
  // One channel of the board signal: what a browser that opens the line-in in mono delivers.
  // Its own Chromium: the fake device's file is fixed when the browser starts.
  writeFileSync(monoPath, monoWav(readFileSync(wavPath)));
  const browser = await playwright.chromium.launch(fakeAudioInput(monoPath).launchOptions);
  try {
    const page = await browser.newPage({ baseURL });
    await page.goto('/capture');
    await page.getByRole('button', { name: 'Start capture' }).click();
    await expect(page.getByRole('status')).toHaveText(
      /^Mono input · \d+(\.\d+)? kHz · this browser gave a mono input: pick the line-in and make sure it is set to stereo$/,
      { timeout: 20_000 },
    );
    await page.getByRole('button', { name: 'Stop capture' }).click();
  } finally {
    await browser.close();
  }
});

/** The left channel of a 16-bit stereo WAV (canonical 44-byte header) as a mono WAV. */
function monoWav(stereo: Buffer): Buffer {
  const rate = stereo.readUInt32LE(24);
  const frames = (stereo.length - 44) / 4;
  const out = Buffer.alloc(44 + frames * 2);
  stereo.copy(out, 0, 0, 44);
  out.writeUInt32LE(36 + frames * 2, 4);
  out.writeUInt16LE(1, 22);
  out.writeUInt32LE(rate * 2, 28);
  out.writeUInt16LE(2, 32);
  out.writeUInt32LE(frames * 2, 40);
  for (let i = 0; i < frames; i++) out.writeInt16LE(stereo.readInt16LE(44 + 4 * i), 44 + 2 * i);
  return out;
}

test('a live take on a session page opened by its edit link alone lands in the session', async ({
  page,
  browser,
}) => {
  test.setTimeout(90_000);
  await page.goto('/');
  await expect(page.getByRole('navigation', { name: 'Main' })).toBeVisible();
  const ws = await workspaceOf(page);
  const made = await (
    await page.request.post(`${ws}/sessions`, { data: { document: { name: 'Live by link' } } })
  ).json();
  // a colleague's browser (the same fake line-in), with its own workspace and the edit link
  const guest = await browser.newContext();
  try {
    const gpage = await guest.newPage();
    await gpage.goto(`/s/${made.edit_token}`);
    await expect(gpage.locator('[data-state="ready"]')).toBeVisible({ timeout: 20_000 });
    const guestWs = await workspaceOf(gpage);
    expect(guestWs).not.toBe(ws);
    const created = gpage.waitForResponse(
      (r) => r.request().method() === 'POST' && /\/uploads$/.test(new URL(r.url()).pathname),
    );
    await gpage.getByRole('button', { name: 'Live from the line-in' }).click();
    const post = await created;
    expect(post.status()).toBe(201);
    expect(new URL(post.url()).pathname).toBe(`/api/s/${made.edit_token}/uploads`);
    await expect(gpage.getByRole('button', { name: 'Stop live' })).toBeVisible({ timeout: 20_000 });
    await gpage.waitForTimeout(3000);
    await gpage.getByRole('button', { name: 'Stop live' }).click();
    await expect(gpage.getByText(/The live take was uploaded and added to this session/)).toBeVisible(
      { timeout: 30_000 },
    );
    await expect(gpage.locator('[data-save-state="saved"]')).toBeVisible({ timeout: 10_000 });
    const guestOwn = (await (await gpage.request.get(`${guestWs}/recordings`)).json()).items;
    expect(guestOwn).toHaveLength(0);
  } finally {
    await guest.close();
  }
  // in the owner's workspace, and in the session's document every link reads
  const owned = (await (await page.request.get(`${ws}/recordings`)).json()).items;
  expect(owned.map((r: { name: string }) => r.name)).toEqual(['live Live by link']);
  const doc = (await (await page.request.get(`/api/s/${made.view_token}`)).json()).document;
  expect(doc.takes.map((t: { recording_id: string }) => t.recording_id)).toEqual([owned[0].id]);
  const rec = await page.request.get(`/api/s/${made.view_token}/recordings/${owned[0].id}`);
  expect(rec.status()).toBe(200);
});

test("the wizard's live sweep, opened by an edit link alone, is followed through the link", async ({
  page,
  browser,
}) => {
  test.setTimeout(120_000);
  await page.goto('/');
  await expect(page.getByRole('navigation', { name: 'Main' })).toBeVisible();
  const ws = await workspaceOf(page);
  const tag = `w${Date.now()}`;
  const sensors = Object.fromEntries(['s1', 's2', 's3', 's4', 's5'].map((p) => [p, `${tag}-${p}`]));
  const board = await (
    await page.request.post(`${ws}/boards`, { data: { name: `Board ${tag}`, sensors } })
  ).json();
  const made = await (
    await page.request.post(`${ws}/sessions`, {
      data: { document: { name: 'Sweep by link', board: board.id } },
    })
  ).json();
  const edit = made.edit_token as string;
  // a colleague's browser (the same fake line-in), with its own workspace and the edit link
  const guest = await browser.newContext();
  try {
    const gpage = await guest.newPage();
    const calls: string[] = [];
    gpage.on('response', (r) => {
      const path = new URL(r.url()).pathname;
      if (/\/(recordings|uploads)(\/|$)/.test(path)) calls.push(`${r.status()} ${path}`);
    });
    await gpage.goto(`/s/${edit}/calibrate`);
    await expect(gpage.getByTestId('calibrate')).toBeVisible({ timeout: 20_000 });
    const guestWs = await workspaceOf(gpage);
    expect(guestWs).not.toBe(ws);
    await expect(gpage.getByRole('combobox', { name: 'frame source' })).toHaveValue('live');
    await gpage.getByRole('button', { name: 'Start', exact: true }).click();
    await expect(gpage.getByRole('status').filter({ hasText: 'listening' })).toBeVisible({
      timeout: 20_000,
    });
    await gpage.waitForTimeout(3000);
    await gpage.getByRole('button', { name: 'Stop', exact: true }).click();
    await expect(gpage.getByRole('status').filter({ hasText: 'stopped' })).toBeVisible({
      timeout: 30_000,
    });
    // the live sweep is the sweep now; computing from it waits for its decode, read by link
    await gpage.getByRole('button', { name: 'Compute every sensor from this sweep' }).click();
    // a still take covers too little for a range: refused with that reason, not "no recording"
    const refused = gpage.locator('[data-error-for="range:s1"]');
    await expect(refused).toBeVisible({ timeout: 60_000 });
    await expect(refused).not.toContainText('no recording');
    const owned = (await (await page.request.get(`${ws}/recordings`)).json()).items;
    expect(owned).toHaveLength(1);
    const id = owned[0].id as string;
    // uploaded, and its status read, through the edit link: nothing went to the guest's workspace
    expect(calls.filter((c) => c.includes('/api/w/'))).toEqual([]);
    expect(calls).toContain(`201 /api/s/${edit}/uploads`);
    expect(
      calls.some(
        (c) =>
          c === `200 /api/s/${edit}/workspace/recordings/${id}` ||
          c === `200 /api/s/${edit}/recordings/${id}`,
      ),
    ).toBe(true);
    const guestOwn = (await (await gpage.request.get(`${guestWs}/recordings`)).json()).items;
    expect(guestOwn).toHaveLength(0);
  } finally {
    await guest.close();
  }
});
