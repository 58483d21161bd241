/**
 * The review page (issue 15) at tablet and phone sizes with touch, in a real Chromium: open a
 * view link, play, scrub by touch, pinch, loop a range, leave a comment; an editor sees and
 * deletes it. Screenshots of each page at each size go to test-results/screenshots/ (README).
 */
import { mkdirSync } from "node:fs";
import { join, resolve } from "node:path";
import { expect, test, type CDPSession, type Page } from "@playwright/test";
import { newWorkspace } from "./workspace";

const SHOTS = resolve(__dirname, "..", "..", "test-results", "screenshots");

const SIZES = [
  { name: "ipad-landscape", width: 1180, height: 820 },
  { name: "ipad-portrait", width: 820, height: 1180 },
  { name: "phone", width: 390, height: 844 },
] as const;

type Pt = { x: number; y: number };

async function touchDrag(
  cdp: CDPSession,
  from: Pt,
  to: Pt,
  steps = 8,
): Promise<void> {
  await cdp.send("Input.dispatchTouchEvent", {
    type: "touchStart",
    touchPoints: [{ x: from.x, y: from.y, id: 1 }],
  });
  for (let k = 1; k <= steps; k++) {
    const x = from.x + ((to.x - from.x) * k) / steps;
    const y = from.y + ((to.y - from.y) * k) / steps;
    await cdp.send("Input.dispatchTouchEvent", {
      type: "touchMove",
      touchPoints: [{ x, y, id: 1 }],
    });
  }
  await cdp.send("Input.dispatchTouchEvent", {
    type: "touchEnd",
    touchPoints: [],
  });
}

async function pinch(
  cdp: CDPSession,
  c: Pt,
  fromGap: number,
  toGap: number,
): Promise<void> {
  const points = (g: number) => [
    { x: c.x - g / 2, y: c.y, id: 1 },
    { x: c.x + g / 2, y: c.y, id: 2 },
  ];
  await cdp.send("Input.dispatchTouchEvent", {
    type: "touchStart",
    touchPoints: points(fromGap),
  });
  for (let k = 1; k <= 10; k++) {
    await cdp.send("Input.dispatchTouchEvent", {
      type: "touchMove",
      touchPoints: points(fromGap + ((toGap - fromGap) * k) / 10),
    });
  }
  await cdp.send("Input.dispatchTouchEvent", {
    type: "touchEnd",
    touchPoints: [],
  });
}

const reviewTime = (page: Page) =>
  page.evaluate(() => window.__review?.playback.time ?? -1);
const cameraDistance = (page: Page) =>
  page.evaluate(() => {
    const v = window.__review?.viewport;
    return v ? v.camera.position.distanceTo(v.controls.target) : -1;
  });

test.describe.configure({ timeout: 240_000 });

for (const size of SIZES) {
  test.describe(size.name, () => {
    test.use({
      viewport: { width: size.width, height: size.height },
      hasTouch: true,
      isMobile: true,
      deviceScaleFactor: 1,
    });

    test(`review a view link by touch (${size.width}×${size.height})`, async ({
      page,
      request,
    }) => {
      mkdirSync(SHOTS, { recursive: true });
      const made = await (
        await request.post(`${await newWorkspace(request)}/demo`, { data: {} })
      ).json();
      await page.goto(`/s/${made.view_token}`);
      await expect(page.locator('.review[data-state="ready"]')).toBeVisible({
        timeout: 90_000,
      });
      await page.waitForFunction(() => Boolean(window.__review?.viewport));
      const cdp = await page.context().newCDPSession(page);

      // the view fills the width and most of the height; every control is a 44 px target
      const view = (await page.locator(".review__viewport").boundingBox())!;
      expect(view.height).toBeGreaterThan(0.45 * size.height);
      if (size.width < 1000)
        expect(view.width).toBeGreaterThan(0.97 * size.width);
      for (const b of await page.getByRole("button").all()) {
        if (!(await b.isVisible())) continue;
        const box = (await b.boundingBox())!;
        expect(
          Math.min(box.width, box.height),
          await b.innerText(),
        ).toBeGreaterThanOrEqual(44);
      }
      await page.waitForTimeout(300);
      await page.screenshot({ path: join(SHOTS, `review-${size.name}.png`) });

      // play, then pause
      await page.getByRole("button", { name: "Play" }).tap();
      await expect
        .poll(() => reviewTime(page), { timeout: 10_000 })
        .toBeGreaterThan(0.3);
      await page.getByRole("button", { name: "Pause" }).tap();
      await expect(page.getByRole("button", { name: "Play" })).toBeVisible();
      // drawn in the render worker once it has drawn a frame (the main thread's first canvas
      // is gone), and the toolbar says so
      await expect
        .poll(() => page.evaluate(() => window.__review!.viewport!.where))
        .toBe("worker");
      await expect(page.getByTestId("renderer")).toHaveText("worker");
      await expect(page.locator(".review__viewport canvas")).toHaveCount(1);
      // paused, the still view is not drawn again frame after frame (the follow settles)
      await page.waitForTimeout(1500);
      const drawsPaused = await page.evaluate(() => ({ ...window.__review!.viewport!.draws }));
      await page.waitForTimeout(1500);
      const drawsLater = await page.evaluate(() => ({ ...window.__review!.viewport!.draws }));
      expect(drawsLater.drawn - drawsPaused.drawn).toBeLessThanOrEqual(3);
      expect(drawsLater.skipped - drawsPaused.skipped).toBeGreaterThan(20);

      // scrub by touch on the strip (below the loop band): to 60 % of the take
      const tl = (await page.locator(".review__timeline").boundingBox())!;
      const duration = await page.evaluate(
        () => window.__review?.playback.duration ?? 0,
      );
      expect(duration).toBeGreaterThan(10);
      const y = tl.y + tl.height * 0.75;
      await touchDrag(
        cdp,
        { x: tl.x + 0.2 * tl.width, y },
        { x: tl.x + 0.6 * tl.width, y },
      );
      expect(Math.abs((await reviewTime(page)) - 0.6 * duration)).toBeLessThan(
        0.02 * duration,
      );
      await expect(page.getByTestId("time")).toContainText(
        `${Math.floor((0.6 * duration) / 60)}:`,
      );

      // pinch out: the camera comes closer
      const before = await cameraDistance(page);
      await pinch(
        cdp,
        { x: view.x + view.width / 2, y: view.y + view.height / 2 },
        60,
        260,
      );
      await expect.poll(() => cameraDistance(page)).toBeLessThan(0.85 * before);

      // one-finger drag orbits; front view is one tap
      await page.getByRole("radio", { name: "Front" }).tap();
      const front = await page.evaluate(() => {
        const v = window.__review!.viewport!;
        const d = v.camera.position.clone().sub(v.controls.target).normalize();
        return d.x;
      });
      expect(front).toBeGreaterThan(0.95);

      // loop a range: drag across the top band from 30 % to 50 %
      const band = tl.y + tl.height * 0.15;
      await touchDrag(
        cdp,
        { x: tl.x + 0.3 * tl.width, y: band },
        { x: tl.x + 0.5 * tl.width, y: band },
      );
      await expect(page.getByTestId("loop")).toBeVisible();
      const loop = await page.evaluate(
        () => window.__review?.timeline.loop ?? null,
      );
      expect(loop).not.toBeNull();
      expect(Math.abs(loop!.a - 0.3 * duration)).toBeLessThan(0.03 * duration);
      expect(Math.abs(loop!.b - 0.5 * duration)).toBeLessThan(0.03 * duration);
      await page.getByRole("radio", { name: "2×" }).tap();
      await page.getByRole("button", { name: "Play" }).tap();
      // played for longer than the range lasts at 2×: still inside it
      await page.waitForTimeout(
        Math.min(((loop!.b - loop!.a) / 2) * 1000 + 800, 8000),
      );
      const inLoop = await reviewTime(page);
      expect(inLoop).toBeGreaterThanOrEqual(loop!.a - 0.05);
      expect(inLoop).toBeLessThanOrEqual(loop!.b + 0.1);
      await page.getByRole("button", { name: "Pause" }).tap();

      // a frame step moves by exactly one frame, to that frame's time
      const f1 = await page.evaluate(() => window.__review!.playback.frame());
      await page.getByRole("button", { name: "Next frame" }).tap();
      const after = await page.evaluate(() => {
        const p = window.__review!.playback;
        return { frame: p.frame(), time: p.time, t: p.t[p.frame()]! - p.start };
      });
      expect(after.frame).toBe(f1 + 1);
      expect(after.time).toBeCloseTo(after.t, 6);

      // leave a comment at the current time
      const comments = page.getByRole("button", { name: /^Comments/ });
      if ((await comments.getAttribute("aria-pressed")) !== "true")
        await comments.tap();
      const at = await page.evaluate(() => window.__review!.timeS);
      await page
        .getByLabel("Comment", { exact: true })
        .fill(`elbow drops (${size.name})`);
      await page.getByLabel("Your name (optional)").fill("Director");
      await page.getByRole("button", { name: /^Comment at/ }).tap();
      await expect(page.getByText("Comment left at")).toBeVisible();
      await expect(
        page.getByRole("button", { name: /elbow drops/ }),
      ).toBeVisible();
      await page.getByRole("radio", { name: "Gravity" }).tap();
      await page.waitForTimeout(300);
      // the comment sheet leaves the figure's view whole: beside it, or under it on a narrow
      // screen, never over it
      const shown = (await page.locator(".review__viewport").boundingBox())!;
      const sheet = (await page.locator(".review__comments").boundingBox())!;
      expect(shown.height).toBeGreaterThan(0.3 * size.height);
      if (size.width < 1000)
        expect(sheet.y).toBeGreaterThanOrEqual(shown.y + shown.height - 1);
      else expect(sheet.x).toBeGreaterThanOrEqual(shown.x + shown.width - 1);
      await page.screenshot({
        path: join(SHOTS, `review-comments-${size.name}.png`),
      });
      // stored with the session, at that time, by that name
      const stored = (
        await (await request.get(`/api/s/${made.edit_token}/comments`)).json()
      ).items;
      expect(stored).toHaveLength(1);
      expect(stored[0].author).toBe("Director");
      expect(Math.abs(stored[0].t_s - at)).toBeLessThan(0.05);
      // nothing on the page edits the session
      await expect(page.getByRole("spinbutton")).toHaveCount(0);
      await expect(page.getByRole("button", { name: /Delete/ })).toHaveCount(0);

      // the editor sees it and deletes it
      await page.goto(`/s/${made.edit_token}`);
      await expect(page.locator('[data-state="ready"]')).toBeVisible({
        timeout: 60_000,
      });
      await page.waitForTimeout(300);
      await page.screenshot({
        path: join(SHOTS, `session-${size.name}.png`),
        fullPage: true,
      });
      await page.getByRole("button", { name: /Delete the comment at/ }).tap();
      await expect(page.getByText("No comments yet.")).toBeVisible();
      expect(
        (await (await request.get(`/api/s/${made.view_token}/comments`)).json())
          .items,
      ).toHaveLength(0);

      // the other pages at this size
      for (const [name, path] of [
        ["home", "/"],
        ["capture", "/capture"],
        ["upload", "/upload"],
        ["calibrate", `/s/${made.edit_token}/calibrate`],
      ] as const) {
        await page.goto(path);
        await page.waitForTimeout(800);
        await page.screenshot({
          path: join(SHOTS, `${name}-${size.name}.png`),
          fullPage: true,
        });
      }
    });
  });
}
