/**
 * The whole path (issue 12, item 7), through the UI only, as a newcomer following the README:
 * simulate a sweep, a legs calibration take and the CMU walk with the CLI, upload the three,
 * make a session, give it the board, range-calibrate from the sweep, mounting-calibrate with the
 * legs template, play the walk with the feet on the ground, reload and find everything kept.
 * No API call: what the test reads, a user can see. Screenshots of each step go to
 * test-results/screenshots/walk-NN-*.png.
 */
import { execFileSync } from 'node:child_process';
import { mkdirSync, mkdtempSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join, resolve } from 'node:path';
import { expect, test, type Page } from '@playwright/test';

const repoRoot = resolve(__dirname, '..', '..');
const shots = join(repoRoot, 'test-results', 'screenshots');
const cli = join(repoRoot, '.venv', 'bin', 'accmocap');
const walkBvh = join(repoRoot, 'fixtures', 'motions', 'cmu-07_01-walk.bvh');

let dir = '';
test.beforeAll(() => {
  dir = mkdtempSync(join(tmpdir(), 'accmocap-e2e-walk-'));
  mkdirSync(shots, { recursive: true });
  const sim = (...args: string[]) => execFileSync(cli, ['simulate', ...args], { cwd: dir });
  // the README's commands, through the laptop's sound card
  sim('--motion', 'sweep', '--profile', 'laptop', '--duration', '60', '-o', 'sweep.wav');
  sim(
    '--motion',
    'calibration',
    '--template',
    'legs',
    '--profile',
    'laptop',
    '--duration',
    '30',
    '-o',
    'legs-cal.wav',
  );
  sim(
    '--motion',
    `bvh:${walkBvh}`,
    '--template',
    'legs',
    '--set',
    'speed=0.25',
    '--profile',
    'laptop',
    '--duration',
    '12',
    '-o',
    'walk.wav',
  );
});
test.afterAll(() => {
  if (dir) rmSync(dir, { recursive: true, force: true });
});

test.use({ actionTimeout: 10_000 });

const shot = (page: Page, name: string) =>
  page.screenshot({ path: join(shots, `walk-${name}.png`), fullPage: true });

test('from three simulated WAVs to a walk on the ground, through the UI only', async ({ page }) => {
  test.setTimeout(180_000);
  await page.setViewportSize({ width: 1280, height: 900 });

  // 1. the board, made once on /upload (its five serials), then the three takes
  await page.goto('/upload');
  const board = page.getByRole('combobox', { name: 'Board', exact: true });
  await board.selectOption({ label: 'New board…' });
  await page.getByRole('textbox', { name: 'Board name' }).fill('Legs board');
  for (const p of ['s1', 's2', 's3', 's4', 's5']) {
    await page.getByRole('textbox', { name: `Serial of ${p}` }).fill(`legs-${p}`);
  }
  await page.getByRole('button', { name: 'Save board' }).click();
  await expect(board.locator('option:checked')).toHaveText('Legs board');
  await page
    .getByRole('button', { name: 'Choose files…' })
    .setInputFiles(['sweep.wav', 'legs-cal.wav', 'walk.wav'].map((f) => join(dir, f)));
  const rows = page.getByTestId('upload-item');
  await expect(rows).toHaveCount(3);
  for (const i of [0, 1, 2]) {
    await expect(rows.nth(i).getByTestId('decode-text')).toContainText('decoded', {
      timeout: 60_000,
    });
  }
  // each take's role, guessed from its name and set here
  await expect(page.getByRole('combobox', { name: 'role of sweep.wav' })).toHaveValue(
    'range_sweep',
  );
  await page.getByRole('combobox', { name: 'role of sweep.wav' }).selectOption('range sweep');
  await page
    .getByRole('combobox', { name: 'role of legs-cal.wav' })
    .selectOption('mounting calibration');
  await page.getByRole('combobox', { name: 'role of walk.wav' }).selectOption('motion');
  await shot(page, '01-upload');

  // 2. the next step is on the page: a session of these takes, with the legs
  const next = page.getByTestId('new-session');
  await expect(next).toContainText('1 range sweep(s), 1 mounting calibration(s), 1 motion take(s)');
  await next.getByLabel('Session name').fill('Walk on the legs');
  await next.getByLabel('Skeleton').selectOption({ label: 'Legs: pelvis, thighs and shins' });
  await next.getByRole('button', { name: 'Make the session and calibrate' }).click();
  await expect(page.getByTestId('calibrate')).toBeVisible();
  await expect(page.getByRole('heading', { name: 'Calibrate: Walk on the legs' })).toBeVisible();
  // the wizard plays the mounting-calibration take and computes ranges from the sweep
  await expect(
    page.getByRole('combobox', { name: 'frame source' }).locator('option:checked'),
  ).toHaveText('recording: legs-cal.wav');
  await expect(page.getByRole('combobox', { name: 'Sweep' }).locator('option:checked')).toHaveText(
    'sweep.wav',
  );
  // the sweeps first; the board's other takes may still be picked, under "Other takes"
  const sweepSelect = page.getByRole('combobox', { name: 'Sweep' });
  await expect(sweepSelect.locator('optgroup[label="Sweeps"] option')).toHaveText(['sweep.wav']);
  const others = sweepSelect.locator('optgroup[label="Other takes"] option');
  await expect(others).toHaveCount(2);
  expect((await others.allTextContents()).sort()).toEqual(['legs-cal.wav', 'walk.wav']);
  await expect(page.getByTestId('not-a-sweep')).toHaveCount(0);
  await shot(page, '02-wizard');

  // 3. the wizard: sensors onto the bones in the simulator's order (the order listed)
  const bones = ['pelvis', 'right_thigh', 'right_shin', 'left_thigh', 'left_shin'];
  for (const [k, bone] of bones.entries()) {
    await page.getByRole('combobox', { name: `sensor of ${bone}` }).selectOption(`s${k + 1}`);
  }
  // the board came with the session, and its serials
  await expect(page.getByRole('combobox', { name: 'Board', exact: true }).locator('option:checked')).toHaveText(
    'Legs board',
  );
  await expect(page.getByRole('textbox', { name: 'serial of s5' })).toHaveValue('legs-s5');
  // range calibration from the sweep, which the wizard picked by its role
  await page.getByRole('button', { name: 'Compute every sensor from this sweep' }).click();
  await expect(page.getByTestId('range-hint')).toHaveText('5 of 5 sensors range-calibrated.', {
    timeout: 60_000,
  });
  // the board learnt them: its summary says so at once
  await expect(page.getByTestId('board-summary')).toContainText('5 of 5 range calibrated');
  await shot(page, '03-ranges');

  // 4. mounting calibration with the wizard's prompts: the take poses every chain at once
  await page.getByRole('button', { name: 'Calibrate every chain from this take' }).click();
  const chains = ['pelvis', 'right thigh + right shin', 'left thigh + left shin'];
  for (const [i, name] of chains.entries()) {
    const chain = page.locator(`[data-chain="${i}"]`);
    await expect(chain).toContainText(name);
    await expect(chain.getByTestId('pose-prompt')).toContainText('Pose 1', { timeout: 15_000 });
  }
  await expect(page.locator('[data-chain="0"]').getByTestId('pose-prompt')).toContainText(
    'Pose 1: Stand upright and still',
  );
  await expect(page.locator('[data-chain="1"]').getByTestId('pose-prompt')).toContainText(
    'Pose 1: Stand straight, legs hanging',
  );
  await shot(page, '04-pose-prompt');
  for (const i of [0, 1, 2]) {
    await expect(page.locator(`[data-chain="${i}"]`)).toContainText('Calibrated and saved.', {
      timeout: 30_000,
    });
  }
  await expect(page.locator('[data-save-state="saved"]')).toBeVisible({
    timeout: 10_000,
  });
  await shot(page, '05-mounting');

  // 5. the wizard leads on: to the walk, on the session page
  await expect(page.getByTestId('next-step-state')).toHaveText(
    'Every bone with a sensor is calibrated (5 of 5).',
  );
  await page.getByRole('link', { name: 'Play “walk.wav” on the session page' }).click();
  await expect(page.locator('[data-state="ready"]')).toBeVisible({
    timeout: 30_000,
  });
  await expect(page.getByTestId('take-blocked')).toHaveCount(0);
  await expect(page.getByTestId('time')).toContainText('/ 0:1'); // the 12 s walk
  await page.getByRole('button', { name: 'Play' }).click();
  // walking, the feet stay on the grid and the hips at a standing height
  const heights = page.getByTestId('heights');
  const seen: { root: number; lowest: number; text: string }[] = [];
  for (let k = 0; k < 8; k++) {
    await page.waitForTimeout(400);
    const text = (await heights.textContent()) ?? '';
    const lowest = Number(await heights.getAttribute('data-lowest-m'));
    const root = Number(/root (\d+\.\d+) m/.exec(text)?.[1]);
    seen.push({ root, lowest, text });
  }
  await shot(page, '06-walk');
  for (const h of seen) {
    expect(Math.abs(h.lowest)).toBeLessThan(0.005);
    expect(h.text).toContain('lowest joint on the ground');
    expect(h.root).toBeGreaterThan(0.7);
    expect(h.root).toBeLessThan(1.0);
  }
  expect(new Set(seen.map((h) => h.root)).size).toBeGreaterThan(1); // the hips move as it walks

  // 6. reload: the takes in their roles, the calibrations, the walk on the ground
  await page.getByRole('button', { name: 'Pause' }).click();
  await expect(page.locator('[data-save-state="saved"]')).toBeVisible({
    timeout: 10_000,
  });
  await page.reload();
  await expect(page.locator('[data-state="ready"]')).toBeVisible({
    timeout: 30_000,
  });
  const takes = page.getByTestId('takes');
  await expect(takes.getByRole('combobox', { name: 'role of sweep.wav' })).toHaveValue(
    'range_sweep',
  );
  await expect(takes.getByRole('combobox', { name: 'role of legs-cal.wav' })).toHaveValue(
    'mounting_calibration',
  );
  await expect(takes.getByRole('combobox', { name: 'role of walk.wav' })).toHaveValue('motion');
  await expect(takes).toContainText('walk.wav (playing)');
  await expect(page.getByRole('combobox', { name: 'Board', exact: true }).locator('option:checked')).toHaveText(
    'Legs board',
  );
  await expect(page.getByTestId('heights')).toContainText('lowest joint on the ground');
  await shot(page, '07-reloaded');

  await page.getByRole('link', { name: 'Assign sensors and calibrate…' }).click();
  await expect(page.getByTestId('calibrate')).toBeVisible();
  for (const [k, bone] of bones.entries()) {
    await expect(page.getByRole('combobox', { name: `sensor of ${bone}` })).toHaveValue(
      `s${k + 1}`,
    );
    await expect(page.getByRole('textbox', { name: `serial of s${k + 1}` })).toHaveValue(
      `legs-s${k + 1}`,
    );
  }
  await expect(page.getByTestId('range-hint')).toHaveText('5 of 5 sensors range-calibrated.');
  await expect(page.getByRole('combobox', { name: 'Board', exact: true }).locator('option:checked')).toHaveText(
    'Legs board',
  );
  await expect(page.getByTestId('board-summary')).toContainText('5 of 5 range calibrated');
  await expect(page.getByTestId('next-step-state')).toHaveText(
    'Every bone with a sensor is calibrated (5 of 5).',
  );
  await expect(page.locator('[data-chain="2"]')).toContainText(/left shin: poses 89\.\d° apart/);
  await shot(page, '08-wizard-kept');

  await page.getByRole('link', { name: 'Sessions' }).click();
  const listed = page.getByTestId('sessions').locator('tbody tr', { hasText: 'Walk on the legs' });
  await expect(listed.locator('td').nth(1)).toHaveText('3');
  await shot(page, '09-sessions');
});

test('a take the decoder refused opens its session with the reason, not an error page', async ({
  page,
}) => {
  test.setTimeout(60_000);
  // two seconds of stereo silence: the board was not plugged in
  const frames = 2 * 44100;
  const wav = Buffer.alloc(44 + 4 * frames);
  wav.write('RIFF', 0, 'latin1');
  wav.writeUInt32LE(36 + 4 * frames, 4);
  wav.write('WAVEfmt ', 8, 'latin1');
  wav.writeUInt32LE(16, 16);
  wav.writeUInt16LE(1, 20);
  wav.writeUInt16LE(2, 22);
  wav.writeUInt32LE(44100, 24);
  wav.writeUInt32LE(44100 * 4, 28);
  wav.writeUInt16LE(4, 32);
  wav.writeUInt16LE(16, 34);
  wav.write('data', 36, 'latin1');
  wav.writeUInt32LE(4 * frames, 40);
  await page.goto('/upload');
  await page
    .getByRole('button', { name: 'Choose files…' })
    .setInputFiles({ name: 'unplugged.wav', mimeType: 'audio/wav', buffer: wav });
  await expect(page.getByTestId('decode-text')).toContainText('silent', { timeout: 30_000 });

  await page.goto('/recordings');
  const row = page.locator('tbody tr', { hasText: 'unplugged' });
  await row.getByRole('button', { name: 'Open in a new session' }).click();
  await expect(page).toHaveURL(/\/s\/[^/]+$/);
  // the session page, with its takes and the wizard's link, says why this take cannot play
  await expect(page.locator('[data-state="ready"]')).toBeVisible({ timeout: 20_000 });
  await expect(page.getByTestId('take-blocked')).toContainText(
    'its recording could not be decoded: the recording is silent on both channels',
  );
  await expect(page.getByTestId('takes')).toContainText('unplugged');
  // no frames: nothing claims a reliability or a height it does not have
  await expect(page.getByTestId('reliability')).toHaveCount(0);
  await expect(page.getByTestId('heights')).toHaveCount(0);
  await shot(page, '10-refused-take');
});
