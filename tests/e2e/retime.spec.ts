/**
 * The peak timeline end to end (issue 14 items 2–3), in a real Chromium against `accmocap
 * serve`: the demo take, exported as BVH and slowed 2× (a clip keyed in slow motion), imported
 * as a clip and retimed on the peak timeline: both tracks show markers; a marker is dragged
 * (the pair becomes a pin), a pair added by double-click, one deleted, a crossing pair refused,
 * undo; the dtw warp chosen; after a reload the pairs and the method are still there; played, the clip's figure beside the take
 * moves on the take's clock through the time map the page wrote. And the same drag by touch.
 * Then the rest of the timeline: the warp span's handles (drag and keys; the time map and the
 * export cover the span), zoom and pan (wheel, buttons, a drag on the tracks, Fit; by touch a
 * pinch), the method's undo, the sensor pair editor, and a reload that finds them all kept.
 */
import { mkdirSync, readFileSync, writeFileSync } from "node:fs";
import { join } from "node:path";
import { expect, test, type Locator, type Page } from "@playwright/test";

test.describe.configure({ timeout: 180_000 });

async function ready(page: Page): Promise<void> {
  await expect(page.locator('[data-state="ready"]')).toBeVisible({
    timeout: 60_000,
  });
  await page.waitForFunction(() => Boolean(window.__accmocap?.boneEnds()));
}

/** The demo session with the take, slowed 2×, imported as a clip (not chosen yet). */
async function slowClipSession(page: Page, dir: string): Promise<{ token: string; path: string }> {
  await page.goto("/demo");
  await page.getByRole("button", { name: "Open the demo" }).click();
  await expect(page).toHaveURL(/\/s\/[^/]+$/);
  await ready(page);
  const token = new URL(page.url()).pathname.split("/").pop() as string;
  const r = await page.request.get(`/api/s/${token}/export.bvh?fps=60`);
  expect(r.ok()).toBe(true);
  const slow = (await r.text()).replace(
    "Frame Time: 0.016666666667",
    "Frame Time: 0.033333333333",
  );
  mkdirSync(dir, { recursive: true });
  const path = join(dir, "slow.bvh");
  writeFileSync(path, slow);
  await page.getByLabel("import a clip").setInputFiles(path);
  await expect(page.getByTestId("clip-status")).toContainText("Imported", {
    timeout: 20_000,
  });
  await ready(page);
  return { token, path };
}

/** The demo session with the take, slowed 2×, imported as a clip and chosen for retiming. */
async function retimingSession(page: Page, dir: string): Promise<string> {
  const { token } = await slowClipSession(page, dir);
  await page.getByLabel("Clip to retime").selectOption({ label: "slow.bvh" });
  await expect(page.getByTestId("peaks-message")).toContainText(
    "pairs proposed",
  );
  // the tracks in the window: the pointer below works in window coordinates
  await page.getByTestId("take-track").scrollIntoViewIfNeeded();
  return token;
}

const clipMarkers = (page: Page): Locator =>
  page.getByTestId("clip-track").getByRole("button", { name: /^Clip marker/ });
const takeMarkers = (page: Page): Locator =>
  page.getByTestId("take-track").getByRole("button", { name: /^Take marker/ });

/** "Take marker 3 at 4.12 s, pinned" -> 4.12 */
async function timeOf(marker: Locator): Promise<number> {
  const name = (await marker.getAttribute("aria-label")) ?? "";
  return Number(/at (-?[\d.]+) s/.exec(name)?.[1]);
}

async function centre(marker: Locator): Promise<{ x: number; y: number }> {
  const b = await marker.boundingBox();
  if (!b) throw new Error("marker not on screen");
  return { x: b.x + b.width / 2, y: b.y + b.height / 2 };
}

/** The take marker with the widest gap to the next one (so a drag towards it lands clear). */
async function roomiest(page: Page): Promise<number> {
  const n = await takeMarkers(page).count();
  let best = 0;
  let gap = -1;
  for (let i = 0; i + 1 < n; i++) {
    const a = await centre(takeMarkers(page).nth(i));
    const b = await centre(takeMarkers(page).nth(i + 1));
    if (b.x - a.x > gap) {
      gap = b.x - a.x;
      best = i;
    }
  }
  expect(gap).toBeGreaterThan(50); // px: the marker's centre is its own, not a neighbour's
  return best;
}

/** Saved pairs in the document on the server (what a reload reads). */
/**
 * Watches the page while the dtw runs: the longest task on its main thread (a PerformanceObserver
 * of long tasks, ≥ 50 ms) and every text the peak timeline's status line showed.
 */
async function watchDtw(page: Page): Promise<void> {
  await page.evaluate(() => {
    const w = window as unknown as { __dtwWatch: { longestMs: number; texts: string[] } };
    w.__dtwWatch = { longestMs: 0, texts: [] };
    new PerformanceObserver((list) => {
      for (const e of list.getEntries())
        w.__dtwWatch.longestMs = Math.max(w.__dtwWatch.longestMs, e.duration);
    }).observe({ type: "longtask" });
    const status = document.querySelector('[data-testid="peaks-message"]') as Element;
    new MutationObserver(() => w.__dtwWatch.texts.push(status.textContent ?? "")).observe(status, {
      childList: true,
      characterData: true,
      subtree: true,
    });
  });
}

async function dtwWatched(page: Page): Promise<{ longestMs: number; texts: string[] }> {
  return page.evaluate(
    () => (window as unknown as { __dtwWatch: { longestMs: number; texts: string[] } }).__dtwWatch,
  );
}

/** Another tab's save: the session document read, changed by `change`, put back (If-Match). */
async function saveElsewhere(
  page: Page,
  token: string,
  change: (doc: Record<string, any>) => void,
): Promise<void> {
  const got = await (await page.request.get(`/api/s/${token}`)).json();
  change(got.document);
  const put = await page.request.put(`/api/s/${token}`, {
    data: { document: got.document },
    headers: { "If-Match": `"${got.version}"` },
  });
  expect(put.ok()).toBe(true);
}

async function savedPairs(page: Page, token: string) {
  const r = await page.request.get(`/api/s/${token}`);
  const doc = (await r.json()).document;
  return {
    pairs: doc.retiming[0]?.pairs as { take_t: number; source_t: number }[],
    map: doc.clips[0]?.time_map as { take_t: number[]; source_t: number[] },
    method: doc.clips[0]?.time_map?.method as string,
  };
}

test("retime a slowed clip on the peak timeline with a mouse", async ({
  page,
}, info) => {
  const token = await retimingSession(page, info.outputDir);
  const n = await takeMarkers(page).count();
  expect(n).toBeGreaterThanOrEqual(3);
  await expect(clipMarkers(page)).toHaveCount(n);
  // the proposals pair like with like: the clip is the take slowed 2×
  for (let i = 0; i < n; i++) {
    const t = await timeOf(takeMarkers(page).nth(i));
    const s = await timeOf(clipMarkers(page).nth(i));
    expect(Math.abs(s - 2 * t)).toBeLessThan(0.5); // s: measured and synthesised peaks differ
  }

  // drag a take marker half-way to the next: it moves, and the pair becomes a pin
  const i = await roomiest(page);
  const m1 = takeMarkers(page).nth(i);
  const before = await timeOf(m1);
  const a = await centre(m1);
  const b = await centre(takeMarkers(page).nth(i + 1));
  await page.mouse.move(a.x, a.y);
  await page.mouse.down();
  await page.mouse.move((a.x + b.x) / 2, a.y, { steps: 8 });
  await page.mouse.up();
  const dragged = takeMarkers(page).nth(i);
  await expect(dragged).toHaveAccessibleName(/pinned/);
  expect(await timeOf(dragged)).toBeGreaterThan(before + 0.05);

  // add a pair by double-click on the take track, left of the first marker
  const track = page.getByTestId("take-track");
  const box = (await track.boundingBox()) as {
    x: number;
    y: number;
    width: number;
    height: number;
  };
  const first = await centre(takeMarkers(page).nth(0));
  expect(first.x - box.x).toBeGreaterThan(30); // room on the track
  await page.mouse.dblclick(box.x + 6, box.y + box.height / 2);
  await expect(takeMarkers(page)).toHaveCount(n + 1);
  await expect(takeMarkers(page).nth(0)).toHaveAccessibleName(/pinned/);

  // delete one: select it, then the Delete key
  await takeMarkers(page).nth(n).click();
  await page.keyboard.press("Delete");
  await expect(takeMarkers(page)).toHaveCount(n);

  // a crossing pair is refused: drag the first take marker past the third
  const c0 = await centre(takeMarkers(page).nth(0));
  const c3 = await centre(takeMarkers(page).nth(3));
  const firstBefore = await timeOf(takeMarkers(page).nth(0));
  await page.mouse.move(c0.x, c0.y);
  await page.mouse.down();
  await page.mouse.move(c3.x + 10, c0.y, { steps: 10 });
  await page.mouse.up();
  await expect(page.getByTestId("peaks-message")).toContainText(
    "Refused: that pair would cross another",
  );
  expect(await timeOf(takeMarkers(page).nth(0))).toBe(firstBefore);
  await expect(takeMarkers(page)).toHaveCount(n);

  // undo brings the deleted pair back (Undo button), Ctrl+Z removes the added one
  await page.getByRole("button", { name: "Undo" }).click();
  await expect(takeMarkers(page)).toHaveCount(n + 1);
  await page.getByTestId("take-track").click({ position: { x: 2, y: 2 } }); // focus off the select
  await page.keyboard.press("Control+z");
  await expect(takeMarkers(page)).toHaveCount(n);
  await page.getByRole("button", { name: "Redo" }).click();
  await expect(takeMarkers(page)).toHaveCount(n + 1);
  const kept = [];
  for (let i = 0; i < n + 1; i++)
    kept.push(await timeOf(takeMarkers(page).nth(i)));

  // the dtw warp (the clip's curves aligned to the take's): saved as the clip's time map, computed
  // off the main thread (a worker) while the status line says so
  await watchDtw(page);
  await page.getByLabel("Warp").selectOption("dtw");
  await expect
    .poll(async () => (await savedPairs(page, token)).method, { timeout: 20_000 })
    .toBe("dtw");
  await expect(page.getByText("All changes saved")).toBeVisible({
    timeout: 10_000,
  });
  const watched = await dtwWatched(page);
  console.log(`dtw: longest main-thread task ${watched.longestMs.toFixed(0)} ms`);
  // the page stays responsive: on the main thread the dtw's longest task was 1357 ms on this
  // take; in its worker the longest task is the save's render, 95-104 ms measured
  expect(watched.longestMs).toBeLessThan(500);
  expect(watched.texts.some((t) => t.startsWith("Aligning with dtw…"))).toBe(true);
  expect(watched.texts.at(-1)).not.toContain("Aligning");
  const saved = await savedPairs(page, token);
  expect(saved.pairs).toHaveLength(n + 1);
  expect(saved.method).toBe("dtw");
  expect(saved.map.take_t.length).toBeGreaterThan(3 * (n + 1)); // dense, not the pairs
  await page.reload();
  await ready(page);
  await expect(page.getByLabel("Clip to retime")).not.toHaveValue("");
  await expect(takeMarkers(page)).toHaveCount(n + 1);
  for (let i = 0; i < n + 1; i++)
    expect(await timeOf(takeMarkers(page).nth(i))).toBe(kept[i]);
  await expect(page.getByLabel("Warp")).toHaveValue("dtw");

  // play: the clip's figure beside the take moves, on the take's clock through the map
  await page.evaluate(() => window.__accmocap?.playback.seek(1));
  await page.waitForTimeout(300);
  const still = (await page.evaluate(
    () => window.__accmocap?.clipEnds?.() ?? null,
  )) as number[] | null;
  expect(still).not.toBeNull();
  const stillS = await page.evaluate(() => window.__accmocap?.clipSourceS?.() ?? null);
  const stillT = await page.evaluate(
    () => (window.__accmocap?.playback.start ?? 0) + (window.__accmocap?.playback.time ?? 0),
  );
  await page.getByRole("button", { name: "Play", exact: true }).click();
  await page.waitForTimeout(1500);
  await page.getByRole("button", { name: "Pause", exact: true }).click();
  await page.waitForTimeout(300);
  const shown = await page.evaluate(() => ({
    t:
      (window.__accmocap?.playback.start ?? 0) +
      (window.__accmocap?.playback.time ?? 0),
    s: window.__accmocap?.clipSourceS?.() ?? null,
    ends: window.__accmocap?.clipEnds?.() ?? null,
  }));
  expect(shown.t).toBeGreaterThan(1.5);
  const moved = Math.max(
    ...(shown.ends ?? []).map((v, i) => Math.abs(v - (still?.[i] ?? v))),
  );
  expect(moved).toBeGreaterThan(0.01); // metres: the clip's figure moved
  // the clip time shown is the time map's at the take's time
  const { map } = await savedPairs(page, token);
  let k = 0;
  while (k < map.take_t.length - 2 && (map.take_t[k + 1] as number) <= shown.t)
    k++;
  const t0 = map.take_t[k] as number;
  const t1 = map.take_t[k + 1] as number;
  const s0 = map.source_t[k] as number;
  const s1 = map.source_t[k + 1] as number;
  const expected = s0 + ((shown.t - t0) / (t1 - t0)) * (s1 - s0);
  expect(Math.abs((shown.s as number) - expected)).toBeLessThan(1e-6);
  // and it ran faster than the take's clock: the clip is the take slowed 2×
  expect((shown.s as number) - (stillS as number)).toBeGreaterThan(shown.t - stillT);

  // the clip's export link writes it retimed: the take's span at the clip's 30 fps
  const link = page.getByRole("link", {
    name: "export slow.bvh as BVH, retimed on the take's clock",
  });
  const bvh = await (await page.request.get((await link.getAttribute("href")) as string)).text();
  const span = (map.take_t.at(-1) as number) - (map.take_t[0] as number);
  expect(bvh).toContain(`Frames: ${Math.floor(span * 30 + 1e-6) + 1}\n`);
  expect(bvh).toContain("Frame Time: 0.033333333333\n");
});

const spanHandle = (page: Page, end: "start" | "end"): Locator =>
  page
    .getByTestId("span-track")
    .getByRole("button", { name: new RegExp(`^Span ${end} at`) });

/** "[t0, t1]" of the take's clock the tracks show, s from the take's first frame. */
async function viewOf(page: Page): Promise<[number, number]> {
  const v = (await page.getByTestId("peak-tracks").getAttribute("data-view")) ?? "";
  const [a, b] = v.split(",").map(Number);
  return [a as number, b as number];
}

/** The saved retiming (the document a reload reads). */
async function savedRetiming(page: Page, token: string) {
  const doc = (await (await page.request.get(`/api/s/${token}`)).json()).document;
  return {
    retiming: doc.retiming[0] as {
      start_s: number | null;
      end_s: number | null;
      method: string;
      sensor_pairs: { bone: string; position: string }[];
    },
    map: doc.clips[0]?.time_map as { take_t: number[]; source_t: number[]; method: string },
  };
}

test("the span, zoom, the method's undo and the sensor pairs, kept after a reload", async ({
  page,
}, info) => {
  const token = await retimingSession(page, info.outputDir);
  const tracks = page.getByTestId("peak-tracks");
  const box = (await tracks.boundingBox()) as { x: number; y: number; width: number; height: number };
  const n = await takeMarkers(page).count();
  const takeS = (await viewOf(page))[1];
  expect(takeS).toBeGreaterThan(5);

  // -- the span: its start dragged to a quarter of the take, its end nudged by keys ----------
  const start = spanHandle(page, "start");
  await expect(start).toHaveAccessibleName("Span start at 0.00 s");
  expect((await start.boundingBox())?.width).toBeGreaterThanOrEqual(44);
  const a = await centre(start);
  await page.mouse.move(a.x, a.y);
  await page.mouse.down();
  await page.mouse.move(box.x + box.width * 0.25, a.y, { steps: 8 });
  await page.mouse.up();
  const startS = await timeOf(start);
  expect(Math.abs(startS - takeS * 0.25)).toBeLessThan(0.2);
  // the pairs before the new start are gone (one undo step brings them back)
  const inside = await takeMarkers(page).count();
  expect(inside).toBeLessThan(n);
  await expect(page.getByTestId("peaks-message")).toContainText("outside the span removed");
  for (let i = 0; i < inside; i++)
    expect(await timeOf(takeMarkers(page).nth(i))).toBeGreaterThan(startS);
  const end = spanHandle(page, "end");
  const endBefore = await timeOf(end);
  await end.focus();
  await page.keyboard.press("Shift+ArrowLeft"); // 10 frames of the take
  await page.keyboard.press("Shift+ArrowLeft");
  const endS = await timeOf(end);
  expect(endBefore - endS).toBeGreaterThan(0.25); // 20 frames at ~60 Hz: 0.33 s
  expect(endBefore - endS).toBeLessThan(0.42);

  // saved: the warp's ends are the span's, so playback and the export cover the span
  await expect(page.getByText("All changes saved")).toBeVisible({ timeout: 10_000 });
  let saved = await savedRetiming(page, token);
  const kept = await takeMarkers(page).count();
  expect(Math.abs((saved.retiming.end_s as number) - (saved.retiming.start_s as number) - (endS - startS))).toBeLessThan(0.011);
  expect(saved.map.take_t[0]).toBe(saved.retiming.start_s);
  expect(saved.map.take_t.at(-1)).toBe(saved.retiming.end_s);
  expect(saved.map.source_t[0]).toBe(0);
  const link = page.getByRole("link", {
    name: "export slow.bvh as BVH, retimed on the take's clock",
  });
  const bvh = await (await page.request.get((await link.getAttribute("href")) as string)).text();
  const spanS = (saved.retiming.end_s as number) - (saved.retiming.start_s as number);
  expect(bvh).toContain(`Frames: ${Math.floor(spanS * 30 + 1e-6) + 1}\n`);

  // -- zoom: the two closest take markers pulled apart by the wheel until both can be reached
  let gap = Infinity;
  let best = 0;
  let mid = 0;
  for (let i = 0; i + 1 < kept; i++) {
    const p = await centre(takeMarkers(page).nth(i));
    const q = await centre(takeMarkers(page).nth(i + 1));
    if (q.x - p.x < gap) {
      gap = q.x - p.x;
      best = i;
      mid = (p.x + q.x) / 2;
    }
  }
  const pairNo = (i: number) =>
    page.getByTestId("take-track").getByRole("button", { name: new RegExp(`^Take marker ${i + 1} at`) });
  const no = Number(/marker (\d+)/.exec((await takeMarkers(page).nth(best).getAttribute("aria-label")) ?? "")?.[1]) - 1;
  await page.mouse.move(mid, box.y + box.height / 2);
  for (let k = 0; k < 12 && (k < 2 || gap < 60); k++) {
    await page.mouse.wheel(0, -100);
    await page.waitForTimeout(50);
    gap = (await centre(pairNo(no + 1))).x - (await centre(pairNo(no))).x;
  }
  expect(gap).toBeGreaterThanOrEqual(44); // px: each of the two is its own target now
  const zoomed = await viewOf(page);
  expect(zoomed[1] - zoomed[0]).toBeLessThan(takeS / 2);
  await expect(page.getByRole("button", { name: "Fit" })).toBeEnabled();
  // pan: drag the empty band between the tracks to the right: the view moves earlier
  await page.mouse.move(box.x + box.width / 2, box.y + box.height / 2);
  await page.mouse.down();
  await page.mouse.move(box.x + box.width / 2 + 120, box.y + box.height / 2, { steps: 6 });
  await page.mouse.up();
  const panned = await viewOf(page);
  expect(panned[0]).toBeLessThan(zoomed[0] - 0.01);
  expect(panned[1] - panned[0]).toBeCloseTo(zoomed[1] - zoomed[0], 6);
  await page.getByRole("button", { name: "Fit" }).click();
  expect(await viewOf(page)).toEqual([0, takeS]);
  await page.getByRole("button", { name: "Zoom in" }).click();
  const inS = await viewOf(page);
  expect(inS[1] - inS[0]).toBeCloseTo(takeS / 1.5, 6);
  await page.getByRole("button", { name: "Fit" }).click();

  // -- the method is part of the undo history --------------------------------------------
  await expect(page.getByLabel("Warp")).toHaveValue("linear");
  await page.getByLabel("Warp").selectOption("smooth");
  await page.getByRole("button", { name: "Undo" }).click();
  await expect(page.getByLabel("Warp")).toHaveValue("linear");
  await page.getByRole("button", { name: "Redo" }).click();
  await expect(page.getByLabel("Warp")).toHaveValue("smooth");
  await expect(page.getByText("All changes saved")).toBeVisible({ timeout: 10_000 });
  expect((await savedRetiming(page, token)).map.method).toBe("smooth");

  // -- the sensor pairs: sensor 1 compared on nothing, then undone and done again ----------
  const s1 = page.getByLabel("Sensor 1 rides on");
  const s1Bone = await s1.inputValue();
  expect(s1Bone).not.toBe(""); // the demo's sensor 1 sits on a bone the clip drives
  await expect(page.getByLabel("Sensor 2 rides on")).not.toHaveValue("");
  await s1.selectOption("");
  await expect(s1).toHaveValue("");
  await page.getByRole("button", { name: "Undo" }).click();
  await expect(s1).toHaveValue(s1Bone);
  await page.getByRole("button", { name: "Redo" }).click();
  await expect(s1).toHaveValue("");
  await expect(page.getByText("All changes saved")).toBeVisible({ timeout: 10_000 });
  saved = await savedRetiming(page, token);
  expect(saved.retiming.sensor_pairs.length).toBeGreaterThan(0);
  expect(saved.retiming.sensor_pairs.map((p) => p.position)).not.toContain("s1");
  expect(saved.retiming.sensor_pairs.map((p) => p.position)).toContain("s2");

  // -- dtw over the span, with those sensors: its map starts and ends with the span ----------
  await page.getByLabel("Warp").selectOption("dtw");
  await expect
    .poll(async () => (await savedRetiming(page, token)).map.method, { timeout: 20_000 })
    .toBe("dtw");
  await expect(page.getByText("All changes saved")).toBeVisible({ timeout: 20_000 });
  saved = await savedRetiming(page, token);
  expect(saved.map.method).toBe("dtw");
  expect(saved.map.take_t.length).toBeGreaterThan(3 * kept); // dense, not the pairs
  expect(saved.map.take_t[0]).toBeCloseTo(saved.retiming.start_s as number, 6);
  // the last knot on the take's frame grid, within a frame of the span's end
  expect(Math.abs((saved.map.take_t.at(-1) as number) - (saved.retiming.end_s as number))).toBeLessThan(0.02);

  // -- a reload finds it all kept ----------------------------------------------------------
  const startName = await start.getAttribute("aria-label");
  const endName = await end.getAttribute("aria-label");
  await page.reload();
  await ready(page);
  await expect(page.getByLabel("Clip to retime")).not.toHaveValue("");
  await expect(spanHandle(page, "start")).toHaveAccessibleName(startName as string);
  await expect(spanHandle(page, "end")).toHaveAccessibleName(endName as string);
  await expect(page.getByLabel("Warp")).toHaveValue("dtw");
  await expect(page.getByLabel("Sensor 1 rides on")).toHaveValue("");
  await expect(page.getByLabel("Sensor 2 rides on")).not.toHaveValue("");
  await expect(takeMarkers(page)).toHaveCount(kept);
  // and "Span the whole take" gives the take back
  // (with dtw the handles then show the span dtw finds in the whole take, marked as found)
  await page.getByRole("button", { name: "Span the whole take" }).click();
  await expect(spanHandle(page, "start")).toHaveAccessibleName(/^Span start at [\d.]+ s, found by dtw$/, {
    timeout: 20_000,
  });
  await expect.poll(async () => (await savedRetiming(page, token)).retiming.start_s).toBeNull();
});

/** The status line while dtw aligns (and what the clip beside the take plays meanwhile). */
const ALIGNING = /^Aligning with dtw… Until its map arrives, the clip beside the take plays /;

/** The clip time the player shows at take time t (s from the take's first frame). */
async function clipShownAt(page: Page, t: number): Promise<{ t: number; s: number }> {
  await page.evaluate((x) => window.__accmocap?.playback.seek(x), t);
  await page.waitForTimeout(300);
  return page.evaluate(() => ({
    t: (window.__accmocap?.playback.start ?? 0) + (window.__accmocap?.playback.time ?? 0),
    s: window.__accmocap?.clipSourceS?.() ?? NaN,
  }));
}

/** A time map's clip time at take time t (linear between its knots, as playback reads it). */
function mapAt(map: { take_t: number[]; source_t: number[] }, t: number): number {
  let k = 0;
  while (k < map.take_t.length - 2 && (map.take_t[k + 1] as number) <= t) k++;
  const t0 = map.take_t[k] as number;
  const t1 = map.take_t[k + 1] as number;
  const s0 = map.source_t[k] as number;
  const s1 = map.source_t[k + 1] as number;
  return s0 + (Math.min(Math.max(t, t0), t1) - t0) / (t1 - t0) * (s1 - s0);
}

/**
 * The page's dtw worker, answering each job `ms` later than it would (a long take's alignment):
 * the built worker script, served with its message handler wrapped. Nothing else changes.
 */
async function slowDtw(page: Page, ms: number): Promise<void> {
  await page.route(/retimeDtw\.worker[^/]*\.js/, async (route) => {
    const original = await route.fetch();
    const body =
      (await original.text()) +
      `\n;{const h = self.onmessage; self.onmessage = (e) => setTimeout(() => h(e), ${ms});}\n`;
    await route.fulfill({ response: original, body });
  });
}

/** The saved retiming and the clip's time map, with the hash of the inputs it was drawn from. */
async function savedWarp(page: Page, token: string) {
  const doc = (await (await page.request.get(`/api/s/${token}`)).json()).document;
  return {
    retiming: doc.retiming[0] as {
      pairs: { take_t: number; pinned: boolean }[];
      method: string;
      start_s: number | null;
      end_s: number | null;
    },
    map: doc.clips[0]?.time_map as {
      take_t: number[];
      method: string;
      inputs: string | null;
    },
  };
}

test("a reload while dtw runs keeps the edit, and the dtw warp arrives after it", async ({
  page,
}, info) => {
  await slowDtw(page, 4000);
  const token = await retimingSession(page, info.outputDir);
  // dtw chosen: the choice is saved at once (a stand-in linear map, marked stale), the dtw's
  // map seconds later, with the hash of its inputs
  await page.getByLabel("Warp").selectOption("dtw");
  await expect(page.getByTestId("peaks-message")).toHaveText(ALIGNING);
  await expect(page.getByTestId("peaks-message")).toContainText("plays the linear stand-in");
  await expect
    .poll(async () => (await savedWarp(page, token)).retiming?.method, { timeout: 3_000 })
    .toBe("dtw");
  let saved = await savedWarp(page, token);
  expect(saved.map.method).toBe("linear");
  expect(saved.map.inputs).toBeNull();
  const t0 = saved.map.take_t[0] as number; // the stand-in spans the whole take
  // meanwhile the clip beside the take plays that stand-in, and the clip panel says so
  await expect(page.getByTestId("clip-stand-in")).toHaveText(
    "Until dtw’s map arrives, this clip plays on the linear stand-in through the pairs, and " +
      "export waits for it.",
  );
  const standIn = saved.map;
  let shown = await clipShownAt(page, 3);
  expect(Math.abs(shown.s - mapAt(standIn, shown.t))).toBeLessThan(1e-6);
  await expect
    .poll(async () => (await savedWarp(page, token)).map?.method, { timeout: 20_000 })
    .toBe("dtw");
  saved = await savedWarp(page, token);
  expect(saved.map.inputs).toMatch(/^[0-9a-f]{14}$/);
  await expect(page.getByTestId("peaks-message")).not.toHaveText(ALIGNING);
  // dtw's map arrived: the sentence goes, and the clip plays through the dtw map
  await expect(page.getByTestId("clip-stand-in")).toHaveCount(0);
  shown = await clipShownAt(page, 3);
  expect(Math.abs(shown.s - mapAt(saved.map, shown.t))).toBeLessThan(1e-6);
  expect(Math.abs(mapAt(saved.map, shown.t) - mapAt(standIn, shown.t))).toBeGreaterThan(1e-3);

  // the span dtw found is what the handles show, marked as found (no span was chosen)
  expect(saved.retiming.start_s).toBeNull();
  const foundStart = saved.map.take_t[0] as number;
  const foundEnd = saved.map.take_t.at(-1) as number;
  await expect(spanHandle(page, "start")).toHaveAccessibleName(
    `Span start at ${(foundStart - t0).toFixed(2)} s, found by dtw`,
  );
  await expect(spanHandle(page, "end")).toHaveAccessibleName(
    `Span end at ${(foundEnd - t0).toFixed(2)} s, found by dtw`,
  );

  // an edit (a pair pinned: its take marker moved a frame by a key) while dtw aligns again:
  // saved at once; reloaded before the dtw map arrives, the page finds the edit kept, sees the
  // map is stale and aligns again
  const n = await takeMarkers(page).count();
  const pinnedCount = async () =>
    (await savedWarp(page, token)).retiming?.pairs.filter((p) => p.pinned).length;
  await takeMarkers(page).nth(1).focus();
  await page.keyboard.press("ArrowRight");
  await expect(takeMarkers(page).nth(1)).toHaveAccessibleName(/pinned/);
  await expect(page.getByTestId("peaks-message")).toHaveText(ALIGNING);
  await expect.poll(pinnedCount, { timeout: 3_000 }).toBe(1);
  saved = await savedWarp(page, token);
  expect(saved.map.inputs).toBeNull(); // the dtw for this edit has not arrived
  await page.reload();
  await ready(page);
  await expect(takeMarkers(page)).toHaveCount(n);
  await expect(takeMarkers(page).nth(1)).toHaveAccessibleName(/pinned/);
  await expect(page.getByLabel("Warp")).toHaveValue("dtw");
  await expect(page.getByTestId("peaks-message")).toHaveText(ALIGNING);
  await expect
    .poll(async () => (await savedWarp(page, token)).map.method, { timeout: 20_000 })
    .toBe("dtw");
  saved = await savedWarp(page, token);
  expect(saved.retiming.pairs).toHaveLength(n);
  expect(saved.map.inputs).toMatch(/^[0-9a-f]{14}$/);
  await expect(page.getByTestId("peaks-message")).not.toHaveText(ALIGNING);
  // and a reload with the map drawn does not align again
  await page.reload();
  await ready(page);
  await expect(takeMarkers(page)).toHaveCount(n);
  await page.waitForTimeout(500);
  await expect(page.getByTestId("peaks-message")).not.toHaveText(ALIGNING);
  // nor does deleting an unpinned pair: dtw starts from its own pairs around the pins, so its
  // map stays (the same map, still fresh) and the edit is saved
  const drawn = (await savedWarp(page, token)).map;
  await watchDtw(page);
  await takeMarkers(page).nth(2).focus();
  await expect(takeMarkers(page).nth(2)).not.toHaveAccessibleName(/pinned/);
  await page.keyboard.press("Delete");
  await expect(takeMarkers(page)).toHaveCount(n - 1);
  await expect
    .poll(async () => (await savedWarp(page, token)).retiming?.pairs.length, { timeout: 3_000 })
    .toBe(n - 1);
  await page.waitForTimeout(500);
  saved = await savedWarp(page, token);
  expect(saved.map).toEqual(drawn);
  expect((await dtwWatched(page)).texts.some((t) => ALIGNING.test(t))).toBe(false);

  // the found span pinned by its handle (a key press moves it a frame): both ends kept
  saved = await savedWarp(page, token);
  const start = saved.map.take_t[0] as number;
  const end = saved.map.take_t.at(-1) as number;
  await spanHandle(page, "start").focus();
  await page.keyboard.press("ArrowRight");
  await expect
    .poll(async () => (await savedWarp(page, token)).retiming?.start_s, { timeout: 15_000 })
    .not.toBeNull();
  saved = await savedWarp(page, token);
  expect(saved.retiming.start_s as number).toBeCloseTo(start + 1 / 60, 2);
  expect(saved.retiming.end_s as number).toBeCloseTo(end, 6);
  await expect(spanHandle(page, "start")).not.toHaveAccessibleName(/found by dtw/);
});

test("a retiming saved elsewhere while the clip loads: the page follows it and aligns its dtw", async ({
  page,
}, info) => {
  // the case the panel's guard mishandled: the document, opened anew under the panel (a clip
  // import reopens it), holds a retiming for the clip that another tab saved while this tab was
  // still reading the clip's keys; the panel had skipped proposing ("loaded above") without
  // loading it, so it showed no pairs and never saved an edit or a dtw map
  const { token, path } = await slowClipSession(page, info.outputDir);
  let release: () => void = () => undefined;
  const held = new Promise<void>((r) => (release = r));
  await page.route(/\/api\/s\/[^/]+\/clips\/[^/?]+$/, async (route) => {
    if (route.request().method() === "GET") await held; // the panel's read of the clip's keys
    await route.continue();
  });
  await page.getByLabel("Clip to retime").selectOption({ label: "slow.bvh" });
  await expect(page.getByTestId("peaks-message")).toHaveText("Reading the clip…");
  // another tab saves a dtw retiming with two pins, before its dtw arrived (no map)
  const t0 = await page.evaluate(() => window.__accmocap?.playback.start ?? 0);
  const pins = [
    { take_t: t0 + 4, source_t: 8.2, pinned: true },
    { take_t: t0 + 9, source_t: 18.1, pinned: true },
  ];
  await saveElsewhere(page, token, (doc) => {
    doc.retiming = [{ clip: doc.clips[0].id, take: doc.active_take, pairs: pins, method: "dtw" }];
  });
  // this tab reopens the document (a clip imported again), then the clip's keys arrive
  await page.getByLabel("import a clip").setInputFiles(path);
  await expect(page.getByTestId("clip-status")).toContainText("Imported", { timeout: 20_000 });
  await ready(page);
  await watchDtw(page);
  release();
  await expect(takeMarkers(page)).toHaveCount(2);
  await expect(page.getByLabel("Warp")).toHaveValue("dtw");
  await expect
    .poll(async () => (await savedWarp(page, token)).map?.inputs ?? null, { timeout: 20_000 })
    .toMatch(/^[0-9a-f]{14}$/);
  const saved = await savedWarp(page, token);
  expect(saved.map.method).toBe("dtw");
  expect(saved.retiming.pairs.map((p) => p.take_t)).toEqual(pins.map((p) => p.take_t));
  expect((await dtwWatched(page)).texts.some((t) => t.startsWith("Aligning with dtw…"))).toBe(true);
});

/**
 * The page's dtw worker never answering a job with `pins` pinned pairs (a stale job that would
 * run for ever), every other job answered as built; and a count of the workers the page starts
 * (each `new Worker` fetches the script: Playwright's routing bypasses the cache).
 */
async function hangDtw(page: Page, pins: () => number): Promise<{ started: () => number }> {
  let started = 0;
  await page.route(/retimeDtw\.worker[^/]*\.js/, async (route) => {
    started++;
    const original = await route.fetch();
    const body =
      (await original.text()) +
      `\n;{const h = self.onmessage; self.onmessage = (e) => { if (e.data.pairs.filter((p) => p.pinned).length !== ${pins()}) h(e); };}\n`;
    await route.fulfill({ response: original, body });
  });
  return { started: () => started };
}

test("a stale dtw job still running is ended: the newest edit's map is saved, the stale one's never", async ({
  page,
}, info) => {
  // the first dtw job never ends (its worker hangs on it); the edit after it must not wait for
  // it: the runner before waited for the running job's answer whatever, so this edit's map never
  // came; now the stale job's worker is ended and the edit aligned in a fresh one
  const workers = await hangDtw(page, () => 0);
  const token = await retimingSession(page, info.outputDir);
  const pinned = async () =>
    (await savedWarp(page, token)).retiming?.pairs.filter((p) => p.pinned).length;
  await page.getByLabel("Warp").selectOption("dtw"); // the job without pins: hangs
  await expect(page.getByTestId("peaks-message")).toHaveText(ALIGNING);
  await expect.poll(() => workers.started(), { timeout: 10_000 }).toBe(1);
  await takeMarkers(page).nth(1).focus();
  await page.keyboard.press("ArrowRight"); // a pair pinned (moved a frame): answered
  await expect(takeMarkers(page).nth(1)).toHaveAccessibleName(/pinned/);
  const pinnedAt = Date.now();
  await expect
    .poll(async () => (await savedWarp(page, token)).map?.method, { timeout: 20_000 })
    .toBe("dtw");
  console.log(`dtw: the edit after a hung job saved its map ${Date.now() - pinnedAt} ms later`);
  const saved = await savedWarp(page, token);
  expect(await pinned()).toBe(1); // the newest edit's
  expect(saved.map.inputs).toMatch(/^[0-9a-f]{14}$/); // drawn from its inputs
  expect(workers.started()).toBe(2); // the hung worker ended, a fresh one started
  await expect(page.getByTestId("peaks-message")).not.toHaveText(ALIGNING);
  // the next edit reuses the fresh worker
  await takeMarkers(page).nth(2).focus();
  await page.keyboard.press("ArrowRight");
  await expect.poll(pinned, { timeout: 15_000 }).toBe(2);
  await expect
    .poll(async () => (await savedWarp(page, token)).map?.inputs ?? null, { timeout: 20_000 })
    .toMatch(/^[0-9a-f]{14}$/);
  expect(workers.started()).toBe(2);
});

test("a retiming changed in another tab joins this tab's undo history", async ({ page }, info) => {
  const token = await retimingSession(page, info.outputDir);
  const { path } = { path: join(info.outputDir, "slow.bvh") };
  const n = await takeMarkers(page).count();
  // this tab: a pair deleted (saved)
  await takeMarkers(page).nth(1).focus();
  await page.keyboard.press("Delete");
  await expect(takeMarkers(page)).toHaveCount(n - 1);
  await expect(page.getByText("All changes saved")).toBeVisible({ timeout: 10_000 });
  // another tab: the smooth warp and one more pair deleted
  await saveElsewhere(page, token, (doc) => {
    expect(doc.retiming[0].pairs).toHaveLength(n - 1);
    doc.retiming[0].method = "smooth";
    doc.retiming[0].pairs = doc.retiming[0].pairs.slice(0, -1);
  });
  // this tab reads the document again (a clip imported): it shows the other tab's retiming
  await page.getByLabel("import a clip").setInputFiles(path);
  await expect(page.getByTestId("clip-status")).toContainText("Imported", { timeout: 20_000 });
  await ready(page);
  await expect(takeMarkers(page)).toHaveCount(n - 2);
  await expect(page.getByLabel("Warp")).toHaveValue("smooth");
  await expect(page.getByTestId("peaks-message")).toHaveText(
    "Another tab changed this retiming: the timeline shows its version now, and Undo goes back " +
      "to yours.",
  );
  // Undo: this tab's own timeline again (and saved); Undo: its step before; Redo twice: theirs
  await page.getByRole("button", { name: "Undo" }).click();
  await expect(takeMarkers(page)).toHaveCount(n - 1);
  await expect(page.getByLabel("Warp")).toHaveValue("linear");
  await expect
    .poll(async () => (await savedWarp(page, token)).retiming.pairs.length, { timeout: 15_000 })
    .toBe(n - 1);
  expect((await savedWarp(page, token)).retiming.method).toBe("linear");
  await page.getByRole("button", { name: "Undo" }).click();
  await expect(takeMarkers(page)).toHaveCount(n);
  await page.getByRole("button", { name: "Redo" }).click();
  await page.getByRole("button", { name: "Redo" }).click();
  await expect(takeMarkers(page)).toHaveCount(n - 2);
  await expect(page.getByLabel("Warp")).toHaveValue("smooth");
  await expect(page.getByRole("button", { name: "Redo" })).toBeDisabled();
  await expect
    .poll(async () => (await savedWarp(page, token)).retiming.method, { timeout: 15_000 })
    .toBe("smooth");
});

test("each clip keeps its undo history: another clip chosen and this one again, Undo goes on", async ({
  page,
}, info) => {
  const token = await retimingSession(page, info.outputDir);
  // a second clip: the same motion under another name
  const copy = join(info.outputDir, "slow-copy.bvh");
  writeFileSync(copy, readFileSync(join(info.outputDir, "slow.bvh")));
  await page.getByLabel("import a clip").setInputFiles(copy);
  await expect(page.getByTestId("clip-status")).toContainText("Imported", { timeout: 20_000 });
  await ready(page);
  await page.getByLabel("Clip to retime").selectOption({ label: "slow.bvh" });
  const n = await takeMarkers(page).count();
  expect(n).toBeGreaterThanOrEqual(3);
  const savedPairsOf = async (name: string) => {
    const doc = (await (await page.request.get(`/api/s/${token}`)).json()).document;
    const id = doc.clips.find((c: { name: string }) => c.name === name)?.id;
    return doc.retiming.find((r: { clip: string }) => r.clip === id)?.pairs.length;
  };
  // an edit on slow.bvh: a pair deleted
  await takeMarkers(page).nth(1).focus();
  await page.keyboard.press("Delete");
  await expect(takeMarkers(page)).toHaveCount(n - 1);
  await expect.poll(() => savedPairsOf("slow.bvh"), { timeout: 15_000 }).toBe(n - 1);
  // the other clip: its own timeline, with no history yet
  await page.getByLabel("Clip to retime").selectOption({ label: "slow-copy.bvh" });
  await expect(page.getByTestId("peaks-message")).toContainText("pairs proposed", { timeout: 20_000 });
  await expect(page.getByRole("button", { name: "Undo" })).toBeDisabled();
  // slow.bvh again: as it was left, and Undo brings the deleted pair back (and saves it)
  await page.getByLabel("Clip to retime").selectOption({ label: "slow.bvh" });
  await expect(takeMarkers(page)).toHaveCount(n - 1);
  await expect(page.getByRole("button", { name: "Undo" })).toBeEnabled();
  await page.getByRole("button", { name: "Undo" }).click();
  await expect(takeMarkers(page)).toHaveCount(n);
  await expect.poll(() => savedPairsOf("slow.bvh"), { timeout: 15_000 }).toBe(n);
  await expect(page.getByRole("button", { name: "Redo" })).toBeEnabled();
});

test.describe("by touch", () => {
  test.use({ hasTouch: true });

  test("a marker dragged and a pair added by touch", async ({
    page,
  }, info) => {
    await retimingSession(page, info.outputDir);
    const n = await takeMarkers(page).count();
    expect(n).toBeGreaterThanOrEqual(3);
    const i = await roomiest(page);
    const m1 = takeMarkers(page).nth(i);
    const before = await timeOf(m1);
    const a = await centre(m1);
    const b = await centre(takeMarkers(page).nth(i + 1));
    // a finger: touchStart, moves, touchEnd through the DevTools protocol (real touch events)
    const cdp = await page.context().newCDPSession(page);
    const touch = (type: string, x: number, y: number) =>
      cdp.send("Input.dispatchTouchEvent", {
        type,
        touchPoints: type === "touchEnd" ? [] : [{ x, y }],
      });
    await touch("touchStart", a.x, a.y);
    for (let i = 1; i <= 8; i++)
      await touch("touchMove", a.x + ((b.x - a.x) / 2) * (i / 8), a.y);
    await touch("touchEnd", 0, 0);
    const dragged = takeMarkers(page).nth(i);
    await expect(dragged).toHaveAccessibleName(/pinned/);
    expect(await timeOf(dragged)).toBeGreaterThan(before + 0.05);

    // double-tap on the take track adds a pair; the Delete pair button removes it
    const box = (await page.getByTestId("take-track").boundingBox()) as {
      x: number;
      y: number;
      height: number;
    };
    await page.touchscreen.tap(box.x + 6, box.y + box.height / 2);
    await page.touchscreen.tap(box.x + 6, box.y + box.height / 2);
    await expect(takeMarkers(page)).toHaveCount(n + 1);
    await page.touchscreen.tap(
      (await centre(takeMarkers(page).nth(0))).x,
      (await centre(takeMarkers(page).nth(0))).y,
    );
    await page.getByRole("button", { name: "Delete pair" }).tap();
    await expect(takeMarkers(page)).toHaveCount(n);
  });

  test("the span's end dragged and the tracks pinched by touch", async ({ page }, info) => {
    const token = await retimingSession(page, info.outputDir);
    const tracks = page.getByTestId("peak-tracks");
    const box = (await tracks.boundingBox()) as { x: number; y: number; width: number; height: number };
    const takeS = (await viewOf(page))[1];
    const cdp = await page.context().newCDPSession(page);
    const touch = (type: string, points: { x: number; y: number }[]) =>
      cdp.send("Input.dispatchTouchEvent", {
        type,
        touchPoints: points.map((p, id) => ({ ...p, id })),
      });

    // one finger drags the span's end to three quarters of the take
    const end = spanHandle(page, "end");
    const a = await centre(end);
    await touch("touchStart", [a]);
    for (let i = 1; i <= 8; i++)
      await touch("touchMove", [{ x: a.x + (box.x + 0.75 * box.width - a.x) * (i / 8), y: a.y }]);
    await touch("touchEnd", []);
    expect(Math.abs((await timeOf(end)) - 0.75 * takeS)).toBeLessThan(0.2);
    await expect(page.getByText("All changes saved")).toBeVisible({ timeout: 10_000 });
    const { retiming, map } = await savedRetiming(page, token);
    expect(map.take_t.at(-1)).toBe(retiming.end_s);

    // two fingers spread apart on the tracks: zoomed in about them
    const y = box.y + box.height / 2;
    const c = box.x + box.width / 2;
    await touch("touchStart", [
      { x: c - 40, y },
      { x: c + 40, y },
    ]);
    for (let i = 1; i <= 8; i++)
      await touch("touchMove", [
        { x: c - 40 - 20 * i, y },
        { x: c + 40 + 20 * i, y },
      ]);
    await touch("touchEnd", []);
    const v = await viewOf(page);
    expect(v[1] - v[0]).toBeCloseTo(takeS * (80 / 400), 1); // 80 px spread to 400 px
    expect((v[0] + v[1]) / 2).toBeCloseTo(takeS / 2, 1); // about the fingers' middle
    await page.getByRole("button", { name: "Fit" }).tap();
    expect(await viewOf(page)).toEqual([0, takeS]);
  });
});
