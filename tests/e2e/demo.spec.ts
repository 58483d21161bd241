/**
 * The demo session end to end (issue 6), in a real Chromium against `accmocap serve`: open the
 * demo, play it, drag a twist handle, reload and find the key kept; a view link cannot edit.
 */
import { readFileSync } from 'node:fs';
import { resolve } from 'node:path';
import { expect, test, type Page } from '@playwright/test';
import { newWorkspace } from './workspace';
import { CHROMIUM_ARGS } from './playwright.config';

test.describe.configure({ timeout: 90_000 });

async function openDemo(page: Page): Promise<string> {
  await page.goto('/demo');
  await page.getByRole('button', { name: 'Open the demo' }).click();
  await expect(page).toHaveURL(/\/s\/[^/]+$/);
  return new URL(page.url()).pathname;
}

async function ready(page: Page): Promise<void> {
  // the worker decodes the two recordings on first use: allow it time
  await expect(page.locator('[data-state="ready"]')).toBeVisible({
    timeout: 60_000,
  });
  await page.waitForFunction(() => Boolean(window.__accmocap?.viewport));
}

async function dragRing(page: Page, bone: string, fromRad: number, toRad: number): Promise<void> {
  const point = (a: number) =>
    page.evaluate(
      ([b, ang]) => window.__accmocap?.handlePoint(b as string, ang as number) ?? null,
      [bone, a] as const,
    );
  const start = await point(fromRad);
  expect(start).not.toBeNull();
  await page.mouse.move(start!.x, start!.y);
  await page.mouse.down();
  for (let k = 1; k <= 6; k++) {
    const p = await point(fromRad + ((toRad - fromRad) * k) / 6);
    await page.mouse.move(p!.x, p!.y);
  }
  await page.mouse.up();
}

test('the demo plays, a dragged twist handle keys the twist, and the key survives a reload', async ({
  page,
}) => {
  await page.goto('/');
  await openDemo(page);
  await ready(page);
  await expect(page.locator('[data-access="edit"]')).toBeVisible();

  // play for a moment: the clock moves; pause
  await page.getByRole('button', { name: 'Play' }).click();
  await expect
    .poll(() => page.evaluate(() => window.__accmocap?.playback.time ?? 0), {
      timeout: 10_000,
    })
    .toBeGreaterThan(0.5);
  await page.getByRole('button', { name: 'Pause' }).click();
  const pausedAt = await page.evaluate(() => window.__accmocap?.playback.time ?? 0);

  // the torso hangs still at rest: drag the right upper arm's ring a quarter turn
  await expect(page.getByTestId('keys-right_upper_arm')).toHaveText('0 keys');
  await dragRing(page, 'right_upper_arm', 0.3, 0.3 + Math.PI / 2);
  await expect(page.getByTestId('keys-right_upper_arm')).toHaveText('1 key');
  await expect(page.locator('[data-save-state="saved"]')).toBeVisible({
    timeout: 10_000,
  });
  const twist = await page
    .getByRole('spinbutton', { name: 'twist of right_upper_arm in degrees' })
    .inputValue();
  expect(Math.abs(Number(twist) - 90)).toBeLessThan(15);

  await page.reload();
  await ready(page);
  await expect(page.getByTestId('keys-right_upper_arm')).toHaveText('1 key');
  // one key holds everywhere: the same twist at any time
  const after = await page
    .getByRole('spinbutton', { name: 'twist of right_upper_arm in degrees' })
    .inputValue();
  expect(Number(after)).toBe(Number(twist));
  expect(pausedAt).toBeGreaterThan(0);
});

test('the session plays either of its takes, and the choice of an editor is kept', async ({
  page,
}) => {
  await openDemo(page);
  await ready(page);
  await expect(page.getByTestId('time')).toContainText('/ 0:31.');
  await page
    .getByRole('combobox', { name: 'take to play' })
    .selectOption({ label: 'Demo: mounting calibration (upper body: poses V and H)' });
  await ready(page);
  await expect(page.getByTestId('time')).toContainText('/ 0:13.');
  await page.reload();
  await ready(page);
  await expect(page.getByTestId('time')).toContainText('/ 0:13.');
});

test('a view link opens read-only: no handles, no edits, and the server refuses a write', async ({
  page,
  request,
}) => {
  const made = await (
    await request.post(`${await newWorkspace(request)}/demo`, { data: {} })
  ).json();
  await page.goto(`/s/${made.view_token}`);
  await ready(page);
  await expect(page.getByText('View only')).toBeVisible();
  await expect(page.locator('[data-access="view"]')).toBeVisible();
  expect(await page.evaluate(() => window.__accmocap?.viewport?.handles.length)).toBe(0);
  expect(await page.evaluate(() => window.__accmocap?.handlePoint('right_upper_arm'))).toBeNull();
  // no twist inputs (the Export panel's range fields are for view links too)
  await expect(page.getByRole('spinbutton', { name: /^twist of/ })).toHaveCount(0);
  await expect(page.getByRole('button', { name: 'Clear keys' })).toHaveCount(0);
  await expect(page.getByText('Assign sensors and calibrate…')).toHaveCount(0);
  // playing is still allowed
  await page.getByRole('button', { name: 'Play' }).click();
  await expect
    .poll(() => page.evaluate(() => window.__accmocap?.playback.time ?? 0))
    .toBeGreaterThan(0.2);
  // and the server holds the line even if a page tried
  const session = await (await request.get(`/api/s/${made.view_token}`)).json();
  const put = await request.put(`/api/s/${made.view_token}`, {
    headers: { 'If-Match': `"${session.version}"` },
    data: {
      document: {
        ...session.document,
        twist_keys: [{ bone: 'torso', t_s: 0, twist_rad: 1 }],
      },
    },
  });
  expect(put.status()).toBe(403);
});

test('the wizard calibrates the demo right arm from its calibration take, pose by pose', async ({
  page,
}) => {
  await openDemo(page);
  await ready(page);
  await page.getByRole('link', { name: 'Assign sensors and calibrate…' }).click();
  await expect(page.getByTestId('calibrate')).toBeVisible();
  await expect(page.getByRole('combobox', { name: 'frame source' })).toHaveValue(/.+/);
  const arm = page.locator('[data-chain="1"]');
  await expect(arm).toContainText('right upper arm + right forearm');
  // the demo's own calibrations, written by Python, read with their stillness (not 0.000 g)
  await expect(arm).toContainText(/right upper arm: poses 9\d\.\d° apart .*still to 0\.00[1-9] g/);
  await arm.getByRole('button', { name: 'Calibrate' }).click();
  await expect(arm.getByTestId('pose-prompt')).toContainText('Pose 2', {
    timeout: 15_000,
  });
  await expect(arm).toContainText('Calibrated and saved.', { timeout: 20_000 });
  await expect(arm).toContainText(/right forearm: poses \d+\.\d° apart \(off by [0-2]\.\d°\)/);
  await expect(page.locator('[data-save-state="saved"]')).toBeVisible({
    timeout: 10_000,
  });
});

test('two editors on one session: the second save is shown as a conflict, not overwritten', async ({
  browser,
  request,
}) => {
  const made = await (
    await request.post(`${await newWorkspace(request)}/demo`, { data: {} })
  ).json();
  const a = await browser.newPage();
  const b = await browser.newPage();
  for (const p of [a, b]) {
    await p.goto(`/s/${made.edit_token}`);
    await ready(p);
  }
  const twistInput = (p: Page) =>
    p.getByRole('spinbutton', { name: 'twist of left_upper_arm in degrees' });
  await twistInput(a).fill('30');
  await expect(a.locator('[data-save-state="saved"]')).toBeVisible({
    timeout: 10_000,
  });
  await twistInput(b).fill('-45');
  await expect(b.locator('[data-save-state="conflict"]')).toBeVisible({
    timeout: 10_000,
  });
  await expect(b.getByRole('button', { name: 'Reload the latest version' })).toBeVisible();
  // the first editor's key is what the server kept
  const doc = (await (await request.get(`/api/s/${made.view_token}`)).json()).document;
  expect(doc.twist_keys).toHaveLength(1);
  expect(Math.round((doc.twist_keys[0].twist_rad * 180) / Math.PI)).toBe(30);
  await a.close();
  await b.close();
});

test('live from the line-in: the rig follows the frames, torso up and right arm hanging at rest', async ({
  playwright,
  baseURL,
}) => {
  // Chromium's fake audio input plays the demo's wave take, as the board would (DESIGN.md 4);
  // its own browser, since the flags are per launch
  const wav = resolve(__dirname, '..', '..', 'fixtures', 'demo', 'wave.wav');
  const browser = await playwright.chromium.launch({
    executablePath: process.env.ACCMOCAP_CHROMIUM ?? '/usr/bin/chromium',
    args: [
      ...CHROMIUM_ARGS,
      '--use-fake-ui-for-media-stream',
      '--use-fake-device-for-media-stream',
      `--use-file-for-fake-audio-capture=${wav}`,
      '--autoplay-policy=no-user-gesture-required',
    ],
  });
  try {
    const page = await browser.newPage({ baseURL });
    await openDemo(page);
    await ready(page);
    await page.getByRole('button', { name: 'Live from the line-in' }).click();
    await expect(page.getByRole('button', { name: 'Stop live' })).toBeVisible({
      timeout: 15_000,
    });
    // bone direction (limb x in the global frame) from each live quaternion: its z component
    const boneZ = () =>
      page.evaluate(() => {
        const q = window.__accmocap?.liveQuat();
        if (!q) return null;
        const out: number[] = [];
        for (let b = 0; b < q.length / 4; b++) {
          const [x, y, z, w] = q.slice(4 * b, 4 * b + 4) as [number, number, number, number];
          out.push(2 * (x * z - y * w));
        }
        return out;
      });
    // the take opens with six seconds of rest; wait for the demultiplexer to lock
    await expect
      .poll(async () => (await boneZ())?.[0] ?? 0, { timeout: 15_000 })
      .toBeGreaterThan(0.95);
    // all at one moment of the rest (the limbs' filters settle a few frames after the torso's
    // lock; one sample just then read the forearm at -0.87 on a loaded machine): what is still
    // wrong after a few seconds of rest is named with its value
    const hanging = async () => {
      const z = (await boneZ()) ?? [];
      const wrong: string[] = [];
      if (!((z[1] ?? 0) < -0.95)) wrong.push(`right upper arm z ${z[1]}`); // hangs
      if (!((z[3] ?? 0) < -0.9)) wrong.push(`left upper arm z ${z[3]}`); // swinging gently
      if (!((z[4] ?? 0) < -0.9)) wrong.push(`left forearm z ${z[4]}`); // a little bent
      return wrong.join(', ');
    };
    await expect.poll(hanging, { timeout: 3_000 }).toBe('');
    await page.getByRole('button', { name: 'Stop live' }).click();
  } finally {
    await browser.close();
  }
});

test('the wizard range-calibrates a sensor from an uploaded sweep and the server keeps it by serial', async ({
  page,
  request,
}) => {
  const sweep = readFileSync(
    resolve(__dirname, '..', '..', 'fixtures', 'sweep_laptop_16k', 'recording.wav'),
  );
  const ws = await newWorkspace(request);
  const rec = await (
    await request.post(`${ws}/recordings?name=sweep`, {
      headers: { 'Content-Type': 'audio/wav' },
      data: sweep,
    })
  ).json();
  const serial = `e2e-${Date.now()}`;
  const made = await (
    await request.post(`${ws}/sessions`, {
      data: {
        document: {
          name: 'sweep session',
          recordings: [rec.id],
          sensor_serials: { s1: serial },
        },
      },
    })
  ).json();
  await page.goto(`/s/${made.edit_token}/calibrate`);
  await expect(page.getByTestId('calibrate')).toBeVisible();
  const row = page.getByRole('textbox', { name: 'serial of s1' }).locator('..');
  await expect(row).toContainText('no range calibration');
  await row.getByRole('button', { name: 'Compute from the selected sweep' }).click();
  await expect(row).toContainText('range calibrated', { timeout: 60_000 });
  const stored = await request.get(`${ws}/sensors/${serial}/range-calibration`);
  expect(stored.status()).toBe(200);
  expect((await stored.json()).source_recording_id).toBe(rec.id);
});

test('without WebGL the view says why, and a typed twist angle still keys the twist', async ({
  playwright,
  baseURL,
}) => {
  // its own browser: WebGL is off for this launch only
  const browser = await playwright.chromium.launch({
    executablePath: process.env.ACCMOCAP_CHROMIUM ?? '/usr/bin/chromium',
    args: [...CHROMIUM_ARGS, '--disable-webgl', '--disable-3d-apis'],
  });
  try {
    const page = await browser.newPage({ baseURL });
    await openDemo(page);
    await expect(page.locator('[data-state="ready"]')).toBeVisible({ timeout: 60_000 });
    await expect(page.getByText('The 3D view needs WebGL')).toBeVisible();
    await page.getByRole('spinbutton', { name: 'twist of torso in degrees' }).fill('40');
    await expect(page.getByTestId('keys-torso')).toHaveText('1 key');
    await expect(page.locator('[data-save-state="saved"]')).toBeVisible({ timeout: 10_000 });
    const token = new URL(page.url()).pathname.split('/').at(-1) as string;
    const doc = (await (await page.request.get(`/api/s/${token}`)).json()).document;
    expect(Math.round((doc.twist_keys[0].twist_rad * 180) / Math.PI)).toBe(40);
  } finally {
    await browser.close();
  }
});
