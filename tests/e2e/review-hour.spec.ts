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
 *    frame callback) and the interval between frames, with the WebGL draw and without it; the
 *    view is drawn in the render worker, whose own frame intervals and work are read too. The
 *    DevTools throttle does not reach workers (Chromium refuses Emulation.setCPUThrottlingRate
 *    for a worker target, and the page's setting leaves a worker's JS at full speed), so the
 *    worker emulates it: in each animation frame it busy-waits three times that frame's work
 *    before drawing, as CDP's own throttle busy-waits the main
 *    thread (Blink's ThreadCPUThrottler). One more run has the worker clear the canvas instead
 *    of drawing: the frame pipeline's floor in the same conditions. Each run also reads the
 *    browser's CPU per thread from /proc, and what the rest of the machine used.
 *    Three more runs put the throttled main thread at nice 19: CDP's spin runs 3/4 of the wall
 *    time whether the thread has work or not, and on this 2-core machine it takes CPU that the
 *    compositor and the worker need; at nice 19 it yields to them (the thread's own work is
 *    slowed more than 4x then, never less).
 * 3. The same in a second browser with GPU compositing on SwiftShader (no --disable-gpu),
 *    closer to a tablet with a GPU: reported beside the first, asserted only to work.
 *
 * The figures go to test-results/review-hour.md (and the closing note); the assertions are on
 * what a viewer notices (the figure comes before the frames are all in, playing works
 * throughout) and, with a wide margin for a loaded machine, on the frame rate with the draw
 * (bench/review-draw.ts takes the draw apart).
 */
import { mkdirSync, readdirSync, readFileSync, writeFileSync } from "node:fs";
import { setPriority } from "node:os";
import { join, resolve } from "node:path";
import { chromium, expect, test, type Page } from "@playwright/test";
import { CHROMIUM_ARGS } from "./playwright.config";
import { newWorkspace } from "./workspace";

const ROOT = resolve(__dirname, "..", "..");
const OUT = join(ROOT, "test-results");
const HOUR_S = 3600;
const RUNS = 3;
const COMMENTS = 500;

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

function stats(xs: number[]): { median: number; p95: number; late: number } {
  const s = [...xs].sort((a, b) => a - b);
  const at = (q: number) => s[Math.min(s.length - 1, Math.floor(q * s.length))] ?? NaN;
  // the share of frames that came a frame late or more (over 1.5 frames at 60 Hz)
  return { median: at(0.5), p95: at(0.95), late: s.filter((x) => x > 25).length / Math.max(1, s.length) };
}

const TICK_MS = 10; // ms per clock tick (USER_HZ 100)

/** A process's or thread's /proc stat file: its name, its parent and its CPU time (ms). */
function readStat(path: string): { name: string; ppid: number; ms: number } | null {
  try {
    const st = readFileSync(path, "utf8");
    const rest = st.slice(st.lastIndexOf(")") + 2).split(" ");
    return {
      name: st.slice(st.indexOf("(") + 1, st.lastIndexOf(")")),
      ppid: Number(rest[1]),
      ms: (Number(rest[11]) + Number(rest[12])) * TICK_MS,
    };
  } catch {
    return null; // gone
  }
}

/** Every process on the machine now, by pid. */
function processes(): Map<number, { name: string; ppid: number; ms: number }> {
  const out = new Map<number, { name: string; ppid: number; ms: number }>();
  for (const d of readdirSync("/proc")) {
    if (!/^\d+$/.test(d)) continue;
    const st = readStat(`/proc/${d}/stat`);
    if (st) out.set(Number(d), st);
  }
  return out;
}

/** This test worker's descendant processes (the browser's), each with its Chromium process type. */
function browserProcesses(): { pid: number; type: string }[] {
  const parent = new Map([...processes()].map(([pid, p]) => [pid, p.ppid]));
  const mine = (pid: number): boolean => {
    for (let p = pid, k = 0; p > 1 && k < 20; p = parent.get(p) ?? 0, k++) if (p === process.pid) return pid !== process.pid;
    return false;
  };
  const out: { pid: number; type: string }[] = [];
  for (const pid of parent.keys()) {
    if (!mine(pid)) continue;
    try {
      const cl = readFileSync(`/proc/${pid}/cmdline`, "utf8");
      const type = /--type=([a-z-]+)/.exec(cl)?.[1] ?? (/--utility-sub-type=([a-z.]+)/.exec(cl)?.[1] ?? "browser");
      out.push({ pid, type });
    } catch {
      /* gone */
    }
  }
  return out;
}

/** The main threads (tid = pid) of the browser's renderer processes. */
function rendererMainThreads(): number[] {
  return browserProcesses()
    .filter((p) => p.type === "renderer")
    .map((p) => p.pid);
}

/** CPU time (ms) per thread name of this test worker's descendant processes (the browser's). */
function cpuByThread(): Map<string, number> {
  const out = new Map<string, number>();
  for (const { pid, type: pname } of browserProcesses()) {
    let tasks: string[] = [];
    try {
      tasks = readdirSync(`/proc/${pid}/task`);
    } catch {
      continue;
    }
    for (const tid of tasks) {
      const st = readStat(`/proc/${pid}/task/${tid}/stat`);
      if (!st) continue;
      const key = `${pname}:${st.name.replace(/\d+$/, "#")}`;
      out.set(key, (out.get(key) ?? 0) + st.ms);
    }
  }
  return out;
}

/**
 * CPU time (ms) of every process on the machine, by pid (its command's name and its own and its
 * threads' time), and the machine's busy time from /proc/stat: what else ran during a run.
 */
function machineCpu(): {
  busyMs: number;
  stealMs: number;
  procs: Map<number, { name: string; ms: number }>;
} {
  const procs = processes();
  const cpu = readFileSync("/proc/stat", "utf8").split("\n")[0]!.trim().split(/\s+/).slice(1).map(Number);
  // user nice system idle iowait irq softirq steal: busy is the first three and irq, softirq;
  // steal is the time the hypervisor gave this machine's CPUs to another (a virtual machine's)
  const at = (k: number) => cpu[k] ?? 0;
  const busyMs = (at(0) + at(1) + at(2) + at(5) + at(6)) * TICK_MS;
  return { busyMs, stealMs: at(7) * TICK_MS, procs };
}

/**
 * What the machine outside the browser used over a run (cores): all of it (from /proc/stat,
 * minus the browser's threads), its busiest processes by name, and the CPU time the hypervisor
 * took from this virtual machine (steal).
 */
function othersOver(
  m0: ReturnType<typeof machineCpu>,
  m1: ReturnType<typeof machineCpu>,
  browserCores: number,
  ms: number,
): { cores: number; steal: number; top: [string, number][] } {
  const browser = new Set(browserProcesses().map((p) => p.pid));
  const byName = new Map<string, number>();
  for (const [pid, p] of m1.procs) {
    if (browser.has(pid)) continue;
    const d = (p.ms - (m0.procs.get(pid)?.ms ?? 0)) / ms;
    if (d > 0) byName.set(p.name, (byName.get(p.name) ?? 0) + d);
  }
  const top = [...byName].sort((a, b) => b[1] - a[1]).slice(0, 4);
  return {
    cores: Math.max(0, (m1.busyMs - m0.busyMs) / ms - browserCores),
    steal: (m1.stealMs - m0.stealMs) / ms,
    top,
  };
}

/**
 * Plays `ms` of the take and reads the per-frame samples taken meanwhile: the main thread's
 * (the player's frame callback: the clock, the pose, the timeline) and, when the view is drawn
 * in a worker, the worker's (the frames it drew: what the viewer sees of the figure).
 */
async function playFor(page: Page, ms: number) {
  const before = await page.evaluate(async () => {
    const r = window.__review!;
    r.playback.seek(1800);
    r.samples.next = 0;
    const w0 = await r.viewport?.workerStats(true);
    if (!r.playback.playing) r.toggle();
    return { replaced: w0?.replaced ?? 0, empty: w0?.empty ?? 0 };
  });
  const cpu0 = cpuByThread();
  const m0 = machineCpu();
  await page.waitForTimeout(ms);
  const m1 = machineCpu();
  const cpu1 = cpuByThread();
  // the browser's CPU over the run, in cores (CPU ms per wall ms), busiest threads first
  const cpu = [...cpu1]
    .map(([k, v]) => [k, (v - (cpu0.get(k) ?? 0)) / ms] as const)
    .sort((a, b) => b[1] - a[1]);
  const others = othersOver(
    m0,
    m1,
    cpu.reduce((a, [, v]) => a + v, 0),
    ms,
  );
  const s = await page.evaluate(async () => {
    const r = window.__review!;
    const n = Math.min(r.samples.next, r.samples.workMs.length);
    const w = (await r.viewport?.workerStats(true)) ?? null;
    return {
      work: Array.from(r.samples.workMs.subarray(0, n)),
      interval: Array.from(r.samples.intervalMs.subarray(1, n)),
      worker: w && {
        interval: w.intervalMs.slice(1),
        work: w.workMs,
        drawn: w.workMs.length,
        replaced: w.replaced,
        empty: w.empty,
      },
    };
  });
  await page.evaluate(() => {
    const r = window.__review!;
    if (r.playback.playing) r.toggle();
  });
  return {
    work: stats(s.work),
    interval: stats(s.interval),
    frames: s.work.length,
    cpu,
    others,
    worker: s.worker && {
      interval: stats(s.worker.interval),
      work: stats(s.worker.work),
      frames: s.worker.drawn,
      // packets the main thread sent that a newer one replaced before the worker drew them,
      // and the worker's animation frames that found no packet waiting
      replaced: s.worker.replaced - before.replaced,
      empty: s.worker.empty - before.empty,
    },
  };
}

type Run = Awaited<ReturnType<typeof playFor>>;

const ms = (x: { median: number; p95: number }) =>
  `${x.median.toFixed(1)} / ${x.p95.toFixed(1)} ms`;
const late = (x: { late: number }) => `${(100 * x.late).toFixed(1)} % late`;

/** The run's CPU in cores: the total and its busiest threads (process:thread). */
function cpuRow(label: string, r: Run): string {
  const total = r.cpu.reduce((a, [, v]) => a + v, 0);
  const top = r.cpu
    .filter(([, v]) => v >= 0.02)
    .slice(0, 7)
    .map(([k, v]) => `${k} ${v.toFixed(2)}`)
    .join(", ");
  const others = r.others.top
    .filter(([, v]) => v >= 0.01)
    .map(([k, v]) => `${k} ${v.toFixed(2)}`)
    .join(", ");
  return `| ${label} | ${total.toFixed(2)} | ${top} | ${r.others.cores.toFixed(2)}${others ? `: ${others}` : ""}; steal ${r.others.steal.toFixed(2)} |`;
}

/** One table row per playback run: the main thread's rAF and the worker's drawn frames. */
function runRows(label: string, runs: Run[]): string[] {
  return runs.map((r, k) => {
    const w = r.worker;
    const worker = w
      ? `${ms(w.interval)} (${late(w.interval)}) / ${ms(w.work)} (${w.frames}, ${w.replaced} replaced, ${w.empty} empty)`
      : "no worker";
    const settling = k === 0 ? " (the resolution settling)" : "";
    return `| ${label}, run ${k + 1} of ${runs.length}${settling}: main rAF interval (late) / JS per frame (frames); worker frame interval (late) / work per frame (frames drawn); the rest of the machine (the hypervisor's steal) | ${ms(r.interval)} (${late(r.interval)}) / ${ms(r.work)} (${r.frames}); ${worker}; ${r.others.cores.toFixed(2)} cores (steal ${r.others.steal.toFixed(2)}) |`;
  });
}

test.describe.configure({ timeout: 600_000 });
// Playwright's trace records a screencast, which asks the compositor for a copy of every frame:
// an extra render pass, a readback and a JPEG encode per frame (the compositor's CPU per frame
// was 18 ms with it, 3.4 ms without). Its DOM snapshots serialise the whole page before and
// after every call, in the page's main thread: with the session's 500 comments in the list,
// about 125 ms of the throttled main thread each, twice at the start of every measured run
// (a Chromium trace: 2 EvaluateScript tasks, 250 ms in 3.3 s, against 37 ms without comments),
// which the figure's frames paid for. A viewer's tablet does neither; the trace keeps the
// network and console for a failure
test.use({
  viewport: { width: 1180, height: 820 },
  hasTouch: true,
  deviceScaleFactor: 1,
  trace: { mode: "retain-on-failure", screenshots: false, snapshots: false },
});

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
          // a busy review: 500 comments through the hour, stored with the session, so the page
          // loads them as a viewer's would (the list, and the marks on the timeline)
          comments: Array.from({ length: COMMENTS }, (_, k) => ({
            id: `c${k}`,
            t_s: k * 7.2 + 1,
            text: `Comment ${k + 1}: the left elbow drifts here`,
            author: k % 3 ? "Reviewer" : null,
            created_at: new Date(Date.UTC(2026, 11, 1, 12, 0, k % 60)).toISOString(),
          })),
        },
      },
    })
  ).json();
  expect(made.view_token, JSON.stringify(made)).toBeTruthy();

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
  // the figure in under 2 s (issue 15; 0.39-0.77 s measured, the worker's start not waited for)
  expect(first.atMs).toBeLessThan(2000);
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

  // 2. playback under a 4x CPU throttle, with the session's 500 comments in the list and on
  // the timeline
  await expect(page.getByRole("button", { name: /^Comments/ })).toContainText(String(COMMENTS));
  const soft = await throttledPlayback(page, true, false, true);
  await page.screenshot({ path: join(OUT, "screenshots", "review-hour-throttled.png") });
  const drawn = soft.runs[RUNS - 1]!;
  const view = soft.view;
  const yielding = await throttledPlayback(page, false, true);
  // the same page drawn on the main thread (`?render=main`), in the same conditions, to compare
  await page.goto(`/s/${made.view_token}?render=main`);
  await page.waitForFunction(
    () => performance.getEntriesByName("accmocap:frames-complete").length > 0,
    undefined,
    { timeout: 120_000 },
  );
  const onMain = await throttledPlayback(page, false);
  // 3. the same on GPU compositing (SwiftShader as the GPU, no --disable-gpu): closer to a
  // tablet with a GPU; measured and reported, asserted only to work
  const browser = await chromium.launch({
    executablePath: process.env.ACCMOCAP_CHROMIUM ?? "/usr/bin/chromium",
    args: [
      ...CHROMIUM_ARGS.filter((a) => a !== "--disable-gpu"),
      "--use-angle=swiftshader",
      "--enable-unsafe-swiftshader",
    ],
  });
  let gpu: Awaited<ReturnType<typeof throttledPlayback>>;
  let gpuFirstMs = NaN;
  try {
    const gpuPage = await browser.newPage({
      viewport: { width: 1180, height: 820 },
      hasTouch: true,
      deviceScaleFactor: 1,
      baseURL: test.info().project.use.baseURL,
    });
    await gpuPage.goto(`/s/${made.view_token}`);
    await gpuPage.waitForFunction(
      () =>
        performance.getEntriesByName("accmocap:frames-complete").length > 0 &&
        performance.getEntriesByName("accmocap:first-pose").length > 0,
      undefined,
      { timeout: 120_000 },
    );
    gpuFirstMs = await gpuPage.evaluate(
      () => performance.getEntriesByName("accmocap:first-pose")[0]!.startTime,
    );
    gpu = await throttledPlayback(gpuPage, false);
    await gpuPage.screenshot({
      path: join(OUT, "screenshots", "review-hour-throttled-gpu.png"),
    });
  } finally {
    await browser.close();
  }
  expect(gpu.view.where).toBe("worker");
  expect(gpu.runs[RUNS - 1]!.worker!.frames).toBeGreaterThan(10);

  const kb = (b: number) => `${(b / 1024).toFixed(0)} KB`;
  const viewRow = (v: typeof view) =>
    `${v.calls} / ${v.triangles}, ${v.multisampled ? "on" : "off"}, ${v.ratio.toFixed(2)} (of ${v.maxRatio}, floor ${v.minRatio}; ${v.changes} changes), drawn in the ${v.where}`;
  const lines = [
    `One-hour take (${first.detail.total} frames, ${first.duration.toFixed(0)} s), 1180×820, Chromium headless, software WebGL (SwiftShader), loopback \`accmocap serve\`; CPU throttled 4× by CDP on the main thread, emulated 4× in the render worker (CDP's throttle does not reach workers)`,
    "",
    "| what | figure |",
    "| --- | --- |",
    `| page DOMContentLoaded (from navigation start) | ${loading.domContentLoadedMs.toFixed(0)} ms |`,
    `| first frames range in (${kb(head.bytes)}) | ${head.endMs.toFixed(0)} ms |`,
    `| **first rendered pose (from navigation start)** | **${first.atMs.toFixed(0)} ms** (${first.detail.loaded} frames in) |`,
    `| every frame in and solved (${loading.requests.length} range requests) | ${loading.completeMs.toFixed(0)} ms |`,
    ...runRows("software compositing (--disable-gpu)", soft.runs),
    `| software compositing: draw calls / triangles a frame, multisampling, pixel ratio at the end | ${viewRow(view)} |`,
    ...runRows("software compositing, the worker clearing instead of drawing (the frame pipeline's floor)", [soft.pipeline!]).map((r) => r.replace(", run 1 of 1 (the resolution settling)", "")),
    ...runRows("software compositing, the throttled main thread at nice 19", yielding.runs),
    ...runRows("software compositing, drawn on the main thread (?render=main) for comparison", onMain.runs),
    `| the same on the main thread: draw calls / triangles, multisampling, pixel ratio at the end | ${viewRow(onMain.view)} |`,
    `| software compositing, without the WebGL draw: main rAF interval / JS per frame | ${ms(soft.undrawn.interval)} / ${ms(soft.undrawn.work)} |`,
    `| GPU compositing on SwiftShader: first rendered pose | ${gpuFirstMs.toFixed(0)} ms |`,
    ...runRows("GPU compositing on SwiftShader", gpu.runs),
    `| GPU compositing: draw calls / triangles, multisampling, pixel ratio at the end | ${viewRow(gpu.view)} |`,
  ];
  lines.push(
    "",
    "The browser's CPU over one 8 s run, in cores (CPU time over wall time; the machine has 2). CDP's throttle busy-waits in the throttled thread's signal handler, so the renderer's main thread is busy most of the time even when idle; `gpu-process:Thread<##>` are SwiftShader's rasterisers, `VizCompositorTh` the software compositor:",
    "",
    "| run | total | busiest threads | the rest of the machine (cores: busiest processes; the hypervisor's steal) |",
    "| --- | --- | --- | --- |",
    cpuRow("software compositing, in the worker (last run)", soft.runs[RUNS - 1]!),
    cpuRow("software compositing, in the worker, main thread at nice 19 (last run)", yielding.runs[RUNS - 1]!),
    cpuRow("software compositing, on the main thread (last run)", onMain.runs[RUNS - 1]!),
    cpuRow("software compositing, without the WebGL draw", soft.undrawn),
    cpuRow("GPU compositing on SwiftShader, in the worker (last run)", gpu.runs[RUNS - 1]!),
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

  // drawn in the worker, and the page says so
  expect(view.where).toBe("worker");
  expect(view.readout).toBe("worker");
  // the timeline's canvas is not drawn again per frame: only its playhead element moves
  expect(soft.timelineDraws).toBeLessThanOrEqual(2 * RUNS);
  // the figure is never drawn below the floor where it still reads, and the page says so
  expect(view.ratio).toBeGreaterThanOrEqual(view.minRatio);
  if (view.ratio < view.maxRatio) expect(view.resolution).toMatch(/Resolution \d+ %/);
  // what the viewer sees, software compositing, 4x throttle on the main thread and emulated in
  // the worker. Measured on the 2-core machine with the session's 500 comments, in the whole
  // suite on clean clones (four CI runs): the page's frames (clock, timeline, controls) at
  // 16.7 / 16.7-16.8 ms (median / p95, 0.2-1.0 % late); the figure's frames in the worker at
  // 16.7 / 16.8 ms, 0.4-2.8 % late, 468-481 of 480 in 8 s (3-13 % late last round, with the
  // figure in 12 draw calls). With the machine running our JS three times slower (one CI run's
  // later comparison runs) 6-12 % late; with other jobs on the machine (load 4-7) 16.7 /
  // 33-50 ms and 320-420 frames (last round). The bounds leave room for load and fail when
  // either thread's frames come a vsync late as a rule, or the figure misses half of the page's
  // frames (as with the screencast or a too-costly draw)
  for (const r of soft.runs.slice(1)) {
    expect(r.interval.median).toBeLessThanOrEqual(20);
    expect(r.worker!.interval.median).toBeLessThanOrEqual(20);
    expect(r.worker!.frames).toBeGreaterThan(0.5 * r.frames);
  }
  // the figure stutters (a frame a vsync late or more) less than one frame in ten in the
  // better of the settled runs (it was one in five): 0.4-2.8 % in the whole suite now, 3-13 %
  // last round, 16-18 % with the round before's figure, 33-45 % with the screencast; the
  // page's 500 comments cost nothing measurable once the trace's DOM snapshots were off (5-8 %
  // with them against 5-7 % without comments, on the demo)
  expect(Math.min(...soft.runs.slice(1).map((r) => r.worker!.interval.late))).toBeLessThan(0.1);
  expect(onMain.view.where).toBe("main");
  // the grid, the shadow and the figure in one call each (12 calls before, 31 before that: a
  // software rasteriser pays for each; with a third of a core of other load, the figure's late
  // frames went from 3-7 % to 2-4 % with this and the stricter adaptive resolution)
  expect(view.calls).toBeLessThanOrEqual(4);
  // the rasteriser's time goes with the triangles too: 3 064 on the hour's rig (3 352 with
  // balls and discs hidden inside other balls, 7 314 before that, when the figure's late
  // frames were 16-18 % against 5-13 % in a quiet A/B)
  expect(view.triangles).toBeLessThanOrEqual(3100);
  expect(soft.undrawn.frames).toBeGreaterThanOrEqual(0.9 * drawn.frames);
  // clearing only, the worker keeps up with the page at least as well as drawing
  expect(soft.pipeline!.worker!.frames).toBeGreaterThan(0.5 * soft.pipeline!.frames);

});

/**
 * Three playback runs with the draw (the first lets the adaptive resolution settle) and one
 * without it, the main thread throttled 4× by CDP and the render worker 4× by emulation.
 */
async function throttledPlayback(
  page: Page,
  undrawnRun: boolean,
  spinYields = false,
  clearRun = false,
) {
  const cdp = await page.context().newCDPSession(page);
  await cdp.send("Emulation.setCPUThrottlingRate", { rate: 4 });
  // CDP's throttle spins the renderer's main thread for 3/4 of the wall time, idle or not; at
  // nice 19 that spin (and the thread's own work, slowed further) gives way to the others
  const mains = spinYields ? rendererMainThreads() : [];
  for (const tid of mains) setPriority(tid, 19);
  await page.evaluate(() => window.__review!.viewport!.setWorkerThrottle(4)); // no-op on main
  const draws = () => page.evaluate(() => window.__review!.timeline.baseDraws);
  const before = await draws();
  const runs: Run[] = [];
  for (let k = 0; k < RUNS; k++) runs.push(await playFor(page, 8000));
  const timelineDraws = (await draws()) - before;
  const view = await page.evaluate(() => {
    const v = window.__review!.viewport!;
    return {
      where: v.where,
      ratio: v.resolution.ratio,
      maxRatio: v.resolution.settings.maxRatio,
      minRatio: v.resolution.settings.minRatio,
      changes: v.resolution.changes,
      multisampled: v.multisampled,
      calls: v.drawInfo.calls,
      triangles: v.drawInfo.triangles,
      resolution: document.querySelector(".review__resolution:not(.review__renderer)")?.textContent ?? null,
      readout: document.querySelector("[data-testid=renderer]")?.textContent ?? null,
    };
  });
  // the worker's frames with the scene's draw replaced by a clear: what the frame pipeline
  // (commit, read-back, compositing) and the machine cost without the rasteriser's work
  let pipeline: Run | null = null;
  if (clearRun) {
    await page.evaluate(() => window.__review!.viewport!.setWorkerDrawsScene(false));
    pipeline = await playFor(page, 8000);
    await page.evaluate(() => window.__review!.viewport!.setWorkerDrawsScene(true));
  }
  let undrawn = runs[0]!;
  if (undrawnRun) {
    await page.evaluate(() => {
      window.__review!.renderScene = false;
    });
    undrawn = await playFor(page, 8000);
    await page.evaluate(() => {
      window.__review!.renderScene = true;
    });
  }
  await page.evaluate(() => window.__review!.viewport!.setWorkerThrottle(1));
  for (const tid of mains) setPriority(tid, 0);
  await cdp.send("Emulation.setCPUThrottlingRate", { rate: 1 });
  await cdp.detach();
  return { runs, view, undrawn, timelineDraws, pipeline };
}
