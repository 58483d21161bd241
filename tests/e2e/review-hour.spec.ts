/**
 * A one-hour take on the review page (issue 15 item 4), through `accmocap serve` on loopback:
 * the demo's arm wave repeated to an hour (16 kHz, 231 MB), uploaded, decoded by the server,
 * played from a view link.
 *
 * 1. First view: the figure is drawn from the first range of binary frames while the rest
 *    loads behind it (performance marks from navigation start: `accmocap:first-pose`, then
 *    `accmocap:frames-complete`); the timeline dims what is not in yet.
 * 2. Playback with the CPU throttled 4× (Emulation.setCPUThrottlingRate), comments on the
 *    timeline: the main thread's work per animation frame (the player's own timing around its
 *    frame callback) and the interval between frames, with the WebGL draw and without it.
 *
 * The figures go to test-results/review-hour.md (and the closing note); the assertions are on
 * what a viewer notices (the figure comes before the frames are all in, playing works
 * throughout) and, with a wide margin for a loaded machine, on the frame rate with the draw
 * (bench/review-draw.ts takes the draw apart).
 */
import { mkdirSync, readFileSync, writeFileSync } from "node:fs";
import { join, resolve } from "node:path";
import { expect, test, type Page } from "@playwright/test";
import { newWorkspace } from "./workspace";

const ROOT = resolve(__dirname, "..", "..");
const OUT = join(ROOT, "test-results");
const HOUR_S = 3600;
const RUNS = 3;

/** The WAV at `path` with its sample data repeated to at least `seconds`. */
function repeatedWav(path: string, seconds: number): Buffer {
  const wav = readFileSync(path);
  let at = 12;
  let fmt: Buffer | null = null;
  let data: Buffer | null = null;
  while (at + 8 <= wav.length) {
    const id = wav.toString("ascii", at, at + 4);
    const size = wav.readUInt32LE(at + 4);
    if (id === "fmt ") fmt = wav.subarray(at + 8, at + 8 + size);
    if (id === "data") data = wav.subarray(at + 8, at + 8 + size);
    at += 8 + size + (size % 2);
  }
  if (!fmt || !data) throw new Error(`${path}: not a WAV`);
  const bytesPerS = fmt.readUInt32LE(8);
  const copies = Math.ceil((seconds * bytesPerS) / data.length);
  const body = Buffer.concat(Array.from({ length: copies }, () => data!));
  const head = Buffer.alloc(12 + 8 + fmt.length + 8);
  head.write("RIFF", 0, "ascii");
  head.writeUInt32LE(head.length - 8 + body.length, 4);
  head.write("WAVE", 8, "ascii");
  head.write("fmt ", 12, "ascii");
  head.writeUInt32LE(fmt.length, 16);
  fmt.copy(head, 20);
  head.write("data", 20 + fmt.length, "ascii");
  head.writeUInt32LE(body.length, 24 + fmt.length);
  return Buffer.concat([head, body]);
}

function stats(xs: number[]): { median: number; p95: number } {
  const s = [...xs].sort((a, b) => a - b);
  const at = (q: number) => s[Math.min(s.length - 1, Math.floor(q * s.length))] ?? NaN;
  return { median: at(0.5), p95: at(0.95) };
}

/** Plays `ms` of the take and reads the player's per-frame samples taken meanwhile. */
async function playFor(page: Page, ms: number) {
  await page.evaluate(() => {
    const r = window.__review!;
    r.playback.seek(1800);
    r.samples.next = 0;
    if (!r.playback.playing) r.toggle();
  });
  await page.waitForTimeout(ms);
  const s = await page.evaluate(() => {
    const r = window.__review!;
    const n = Math.min(r.samples.next, r.samples.workMs.length);
    return {
      work: Array.from(r.samples.workMs.subarray(0, n)),
      interval: Array.from(r.samples.intervalMs.subarray(1, n)),
    };
  });
  await page.evaluate(() => {
    const r = window.__review!;
    if (r.playback.playing) r.toggle();
  });
  return { work: stats(s.work), interval: stats(s.interval), frames: s.work.length };
}

test.describe.configure({ timeout: 600_000 });
test.use({ viewport: { width: 1180, height: 820 }, hasTouch: true, deviceScaleFactor: 1 });

test("a one-hour take: the figure first, the frames behind it; playback under a 4x CPU throttle", async ({
  page,
  request,
}) => {
  const demo = JSON.parse(
    readFileSync(join(ROOT, "fixtures", "demo", "demo.json"), "utf8"),
  );
  const ws = await newWorkspace(request);
  const serials: string[] = demo.serials;
  for (const [k, serial] of serials.entries()) {
    const { index: _, ...calibration } = demo.range_calibration.sensors[k];
    const r = await request.post(`${ws}/sensors/${serial}/range-calibration`, {
      data: { calibration, method: demo.range_calibration.method },
    });
    expect(r.status(), await r.text()).toBe(201);
  }
  const wav = repeatedWav(join(ROOT, "fixtures", "demo", "wave.wav"), HOUR_S);
  const up = await request.post(
    `${ws}/recordings?name=hour&sensors=${serials.join(",")}`,
    { headers: { "Content-Type": "audio/wav" }, data: wav, timeout: 300_000 },
  );
  expect(up.status(), await up.text()).toBe(201);
  const rec = await up.json();
  await expect
    .poll(
      async () => (await (await request.get(`${ws}/recordings/${rec.id}`)).json()).status,
      { timeout: 300_000, intervals: [1000] },
    )
    .toBe("done");
  const made = await (
    await request.post(`${ws}/sessions`, {
      data: {
        document: {
          ...demo.document,
          name: "An hour of arm waves",
          takes: [{ recording_id: rec.id, role: "motion" }],
          active_take: rec.id,
        },
      },
    })
  ).json();

  // 1. first view
  await page.goto(`/s/${made.view_token}`);
  await page.waitForFunction(
    () => performance.getEntriesByName("accmocap:first-pose").length > 0,
    undefined,
    { timeout: 60_000 },
  );
  const first = await page.evaluate(() => {
    const m = performance.getEntriesByName("accmocap:first-pose")[0] as PerformanceMark;
    const r = window.__review!;
    return {
      atMs: m.startTime,
      detail: m.detail as { loaded: number; total: number },
      duration: r.playback.duration,
    };
  });
  // the whole hour is laid out at once, from the first range's headers, but not yet in
  expect(first.duration).toBeGreaterThan(HOUR_S - 1);
  expect(first.detail.total).toBeGreaterThan(200_000);
  expect(first.detail.loaded).toBeLessThan(0.05 * first.detail.total);
  mkdirSync(join(OUT, "screenshots"), { recursive: true });
  await page.screenshot({ path: join(OUT, "screenshots", "review-hour-loading.png") });
  // the rest comes behind it
  await page.waitForFunction(
    () => performance.getEntriesByName("accmocap:frames-complete").length > 0,
    undefined,
    { timeout: 120_000 },
  );
  const loading = await page.evaluate(() => {
    const done = performance.getEntriesByName("accmocap:frames-complete")[0]!;
    const bins = performance
      .getEntriesByType("resource")
      .filter((e) => e.name.includes("/frames.bin")) as PerformanceResourceTiming[];
    const nav = performance.getEntriesByType("navigation")[0] as PerformanceNavigationTiming;
    return {
      completeMs: done.startTime,
      requests: bins.map((e) => ({
        startMs: e.startTime,
        endMs: e.responseEnd,
        bytes: e.encodedBodySize,
        url: e.name,
      })),
      domContentLoadedMs: nav.domContentLoadedEventEnd,
    };
  });
  expect(loading.completeMs).toBeGreaterThan(first.atMs);
  expect(loading.requests.length).toBeGreaterThan(2);
  const head = loading.requests[0]!;
  expect(head.url).toContain("count=");
  expect(head.bytes).toBeLessThan(100_000); // the first seconds only
  expect(await page.evaluate(() => window.__review!.playback.limit)).toBe(Infinity);
  // the end of the hour is there to see
  const end = await page.evaluate(() => {
    const r = window.__review!;
    r.playback.seek(r.playback.duration - 30);
    r.update(0);
    return { time: r.playback.time, frame: r.playback.frame(), n: r.playback.t.length };
  });
  expect(end.time).toBeGreaterThan(first.duration - 31);
  expect(end.frame).toBeGreaterThan(end.n - 40 * 60);

  // 2. playback under a 4x CPU throttle, 500 comments on the timeline
  await page.evaluate(() =>
    window.__review!.setComments(Array.from({ length: 500 }, (_, k) => k * 7.2 + 1)),
  );
  const cdp = await page.context().newCDPSession(page);
  await cdp.send("Emulation.setCPUThrottlingRate", { rate: 4 });
  const draws = () => page.evaluate(() => window.__review!.timeline.baseDraws);
  const before = await draws();
  // three runs with the draw: the first lets the adaptive resolution settle
  const runs = [];
  for (let k = 0; k < RUNS; k++) runs.push(await playFor(page, 8000));
  const drawn = runs[RUNS - 1]!;
  // the timeline's canvas is not drawn again per frame: only its playhead element moves
  expect((await draws()) - before).toBeLessThanOrEqual(2 * RUNS);
  const view = await page.evaluate(() => {
    const v = window.__review!.viewport!;
    return {
      ratio: v.resolution.ratio,
      maxRatio: v.resolution.settings.maxRatio,
      minRatio: v.resolution.settings.minRatio,
      changes: v.resolution.changes,
      multisampled: v.multisampled,
      calls: v.renderer.info.render.calls,
      triangles: v.renderer.info.render.triangles,
      readout: document.querySelector(".review__resolution")?.textContent ?? null,
    };
  });
  await page.screenshot({ path: join(OUT, "screenshots", "review-hour-throttled.png") });
  // the figure is never drawn below the floor where it still reads, and the page says so
  expect(view.ratio).toBeGreaterThanOrEqual(view.minRatio);
  if (view.ratio < view.maxRatio) expect(view.readout).toMatch(/Resolution \d+ %/);
  // what this branch reached with the draw (SwiftShader, 4x throttle, 2 shared cores): a
  // median of 16.7-33 ms between frames once settled, where it was 67-150 ms; the bound
  // leaves room for a loaded CI machine and fails on a return to the old draw
  expect(drawn.interval.median).toBeLessThanOrEqual(50);
  expect(view.calls).toBeLessThanOrEqual(14); // 12 on the demo's rig, with the grid
  await page.evaluate(() => {
    window.__review!.renderScene = false;
  });
  const undrawn = await playFor(page, 8000);
  await page.evaluate(() => {
    window.__review!.renderScene = true;
  });
  await cdp.send("Emulation.setCPUThrottlingRate", { rate: 1 });
  expect(drawn.frames).toBeGreaterThan(10);
  expect(undrawn.frames).toBeGreaterThan(drawn.frames);

  const kb = (b: number) => `${(b / 1024).toFixed(0)} KB`;
  const lines = [
    `One-hour take (${first.detail.total} frames, ${first.duration.toFixed(0)} s), 1180×820, Chromium headless, software WebGL (SwiftShader), loopback \`accmocap serve\``,
    "",
    "| what | figure |",
    "| --- | --- |",
    `| page DOMContentLoaded (from navigation start) | ${loading.domContentLoadedMs.toFixed(0)} ms |`,
    `| first frames range in (${kb(head.bytes)}) | ${head.endMs.toFixed(0)} ms |`,
    `| **first rendered pose (from navigation start)** | **${first.atMs.toFixed(0)} ms** (${first.detail.loaded} frames in) |`,
    `| every frame in and solved (${loading.requests.length} range requests) | ${loading.completeMs.toFixed(0)} ms |`,
    `| 4× throttle, playing, 500 comments, last run: JS work per frame, median / p95 | ${drawn.work.median.toFixed(2)} / ${drawn.work.p95.toFixed(2)} ms |`,
    ...runs.map(
      (r, k) =>
        `| same, run ${k + 1} of ${RUNS}${k === 0 ? " (the resolution settling)" : ""}: requestAnimationFrame interval, median / p95 | ${r.interval.median.toFixed(1)} / ${r.interval.p95.toFixed(1)} ms (${(1000 / r.interval.median).toFixed(0)} fps), JS ${r.work.median.toFixed(2)} / ${r.work.p95.toFixed(2)} ms |`,
    ),
    `| the draw: calls / triangles a frame, multisampling, pixel ratio at the end (of ${view.maxRatio}, floor ${view.minRatio}; ${view.changes} changes) | ${view.calls} / ${view.triangles}, ${view.multisampled ? "on" : "off"}, ${view.ratio.toFixed(2)} |`,
    `| same without the WebGL draw: JS work per frame, median / p95 | ${undrawn.work.median.toFixed(2)} / ${undrawn.work.p95.toFixed(2)} ms |`,
    `| same without the WebGL draw: rAF interval, median / p95 | ${undrawn.interval.median.toFixed(1)} / ${undrawn.interval.p95.toFixed(1)} ms (${(1000 / undrawn.interval.median).toFixed(0)} fps) |`,
  ];
  lines.push(
    "",
    "Range requests (ms from navigation start: sent → last byte, bytes):",
    "",
    ...loading.requests.map(
      (r) =>
        `- ${new URL(r.url).search}: ${r.startMs.toFixed(0)} → ${r.endMs.toFixed(0)}, ${kb(r.bytes)}`,
    ),
  );
  const text = lines.join("\n") + "\n";
  console.log(text);
  writeFileSync(join(OUT, "review-hour.md"), text);
});
