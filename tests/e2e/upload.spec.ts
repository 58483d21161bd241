/**
 * The Upload page (issue 5, item 5) in a real Chromium against `accmocap serve`: several
 * recorder WAVs at once, a dropped connection mid-upload that tus resumes, and clear errors
 * for files the board's decoder cannot use, whether the page or the server finds out.
 */
import { execFileSync } from 'node:child_process';
import { mkdtempSync, readFileSync, rmSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join, resolve } from 'node:path';
import { expect, test, type Page } from '@playwright/test';
import { workspaceOf } from './workspace';

const repoRoot = resolve(__dirname, '..', '..');
const fixture = (name: string) => join(repoRoot, 'fixtures', name, 'recording.wav');

/** A canonical 16-bit PCM WAV of silence. */
function pcmWav(channels: number, sampleRateHz: number, seconds: number): Buffer {
  const frames = Math.round(sampleRateHz * seconds);
  const data = frames * channels * 2;
  const b = Buffer.alloc(44 + data);
  b.write('RIFF', 0, 'latin1');
  b.writeUInt32LE(36 + data, 4);
  b.write('WAVEfmt ', 8, 'latin1');
  b.writeUInt32LE(16, 16);
  b.writeUInt16LE(1, 20);
  b.writeUInt16LE(channels, 22);
  b.writeUInt32LE(sampleRateHz, 24);
  b.writeUInt32LE(sampleRateHz * channels * 2, 28);
  b.writeUInt16LE(channels * 2, 32);
  b.writeUInt16LE(16, 34);
  b.write('data', 36, 'latin1');
  b.writeUInt32LE(data, 40);
  return b;
}

function item(page: Page, name: string) {
  return page.getByTestId('upload-item').filter({ hasText: name });
}

/** Frames `accmocap decode` makes of a file, for comparison with the server's. */
function cliFrameCount(wav: string): number {
  const dir = mkdtempSync(join(tmpdir(), 'accmocap-e2e-upload-'));
  try {
    execFileSync(join(repoRoot, '.venv/bin/accmocap'), [
      'decode',
      wav,
      '-o',
      join(dir, 'f.csv'),
      '--quiet',
    ]);
    return readFileSync(join(dir, 'f.csv'), 'utf8').trim().split('\n').length - 1;
  } finally {
    rmSync(dir, { recursive: true, force: true });
  }
}

test('several WAVs upload at once, each decodes, and a dropped connection resumes', async ({
  page,
  request,
}) => {
  test.setTimeout(90_000);
  // The first PATCH of every upload dies mid-way, as on flaky Wi-Fi; tus asks the server
  // where it got to (HEAD) and carries on.
  const broken = new Set<string>();
  await page.route('**/uploads/*', async (route) => {
    const url = route.request().url();
    if (route.request().method() === 'PATCH' && !broken.has(url)) {
      broken.add(url);
      await route.abort('connectionreset');
      return;
    }
    await route.continue();
  });

  await page.goto('/upload');
  await page
    .getByRole('button', { name: 'Choose files…' })
    .setInputFiles([fixture('static_mp3_22k'), fixture('static_lowrate_8k')]);
  // Both files are named recording.wav; the header summary tells them apart.
  const rows = page.getByTestId('upload-item');
  await expect(rows).toHaveCount(2);
  await expect(rows.nth(0)).toContainText('22050 Hz, 16-bit pcm, 4.0 s');
  await expect(rows.nth(1)).toContainText('8000 Hz, 16-bit pcm, 4.0 s');
  for (const i of [0, 1]) {
    await expect(rows.nth(i).getByTestId('upload-text')).toHaveText('uploaded', {
      timeout: 30_000,
    });
    await expect(rows.nth(i).getByTestId('decode-text')).toContainText('decoded', {
      timeout: 45_000,
    });
    await expect(rows.nth(i).getByRole('progressbar', { name: /^decoding of/ })).toHaveAttribute(
      'aria-valuenow',
      '100',
    );
  }
  expect(broken.size).toBe(2); // each upload really lost a PATCH

  // The recordings list has both, decoded, newest first; the server's frames are the CLI's.
  const list = (await (await request.get(`${await workspaceOf(page)}/recordings`)).json()) as {
    items: {
      id: string;
      name: string;
      sample_rate_hz: number;
      status: string;
      frame_count: number;
    }[];
  };
  const bySampleRate = new Map(list.items.map((r) => [r.sample_rate_hz, r]));
  const mp3 = bySampleRate.get(22050);
  const low = bySampleRate.get(8000);
  expect(mp3?.status).toBe('done');
  expect(low?.status).toBe('done');
  expect(mp3?.frame_count).toBe(cliFrameCount(fixture('static_mp3_22k')));
  expect(low?.frame_count).toBe(cliFrameCount(fixture('static_lowrate_8k')));
  // The uploaded bytes are the file's bytes, dropped connection or not.
  const audio = await request.get(`${await workspaceOf(page)}/recordings/${mp3?.id}/audio`);
  expect(Buffer.compare(await audio.body(), readFileSync(fixture('static_mp3_22k')))).toBe(0);

  await page.getByRole('link', { name: 'recordings' }).first().click();
  await expect(
    page.locator(`tr[data-recording-id="${mp3?.id}"]`).getByTestId('recording-status'),
  ).toHaveText('decoded');
});

test('files the decoder cannot use are refused with a reason, dropped or chosen', async ({
  page,
}) => {
  test.setTimeout(60_000);
  await page.goto('/upload');

  // Dropped onto the drop zone: a mono WAV (found by the page, nothing is sent) and an MP3.
  const dataTransfer = await page.evaluateHandle(
    ([mono, mp3]) => {
      const dt = new DataTransfer();
      const bytes = (b64: string) => Uint8Array.from(atob(b64), (c) => c.charCodeAt(0));
      dt.items.add(new File([bytes(mono as string)], 'mono.wav', { type: 'audio/wav' }));
      dt.items.add(new File([bytes(mp3 as string)], 'song.mp3', { type: 'audio/mpeg' }));
      return dt;
    },
    [
      pcmWav(1, 44100, 0.5).toString('base64'),
      Buffer.from('ID3\u0004\u0000\u0000 not audio').toString('base64'),
    ],
  );
  await page.getByTestId('dropzone').dispatchEvent('drop', { dataTransfer });
  await expect(item(page, 'mono.wav').getByRole('alert')).toHaveText(
    'mono.wav has 1 channel(s): the board needs a stereo WAV (left: the multiplexer, right: the sync); record in stereo',
  );
  await expect(item(page, 'song.mp3').getByRole('alert')).toHaveText(
    'song.mp3 is not a WAV file: upload the WAV exactly as the recorder wrote it',
  );

  // Chosen: a stereo WAV at 4 kHz passes the page's check; the server refuses it, and says why.
  await page.getByRole('button', { name: 'Choose files…' }).setInputFiles({
    name: 'slow.wav',
    mimeType: 'audio/wav',
    buffer: pcmWav(2, 4000, 1),
  });
  await expect(item(page, 'slow.wav').getByRole('alert')).toHaveText(
    /^the sample rate is 4000 Hz, the board's signal needs at least 8000 Hz/,
    { timeout: 20_000 },
  );
});

test('a reload mid-upload resumes where the server stopped, not from the start', async ({
  page,
  request,
}) => {
  test.setTimeout(120_000);
  // A long take (2 min, 21 MB: three 8 MB chunks) of silence: it uploads fine and the decoder
  // then says there is no signal, which the page must show as plainly as an upload error.
  const dir = mkdtempSync(join(tmpdir(), 'accmocap-e2e-upload-'));
  const file = join(dir, 'long-take.wav');
  writeFileSync(file, pcmWav(2, 44100, 120));
  try {
    const offsets: string[] = [];
    page.on('request', (r) => {
      if (r.method() === 'PATCH') offsets.push(r.headers()['upload-offset'] ?? '?');
    });
    // The second chunk never arrives: the connection dies and the person reloads the page.
    let patches = 0;
    await page.route('**/uploads/*', async (route) => {
      if (route.request().method() === 'PATCH' && ++patches === 2) {
        await route.abort('connectionreset');
        await page.reload().catch(() => undefined);
        return;
      }
      await route.continue();
    });
    await page.goto('/upload');
    await page.getByRole('button', { name: 'Choose files…' }).setInputFiles(file);
    await expect.poll(() => patches, { timeout: 30_000 }).toBeGreaterThanOrEqual(2);
    await page.waitForLoadState('domcontentloaded');
    await expect(page.getByTestId('upload-item')).toHaveCount(0); // a fresh page

    // The same file again: the browser remembered the upload, the server has its first chunk.
    await page.getByRole('button', { name: 'Choose files…' }).setInputFiles(file);
    const row = page.getByTestId('upload-item');
    await expect(row.getByTestId('upload-text')).toHaveText('uploaded', {
      timeout: 60_000,
    });
    const chunk = String(8 * 1024 * 1024);
    expect(offsets.slice(0, 2)).toEqual(['0', chunk]); // before the reload
    expect(offsets[2]).toBe(chunk); // after it: resumed, not restarted
    await expect(row.getByTestId('decode-text')).toHaveText(/^decoding failed: .+/, {
      timeout: 60_000,
    });
    const list = (await (await request.get(`${await workspaceOf(page)}/recordings`)).json()) as {
      items: { id: string; size_bytes: number }[];
    };
    const size = readFileSync(file).length;
    const rec = list.items.find((r) => r.size_bytes === size);
    expect(rec).toBeDefined();
    const audio = await request.get(`${await workspaceOf(page)}/recordings/${rec?.id}/audio`);
    expect(Buffer.compare(await audio.body(), readFileSync(file))).toBe(0);
  } finally {
    rmSync(dir, { recursive: true, force: true });
  }
});
