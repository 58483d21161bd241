/**
 * Export and clip import end to end (issue 13), in a real Chromium against `accmocap serve`:
 * the Export control downloads the demo take as BVH; that file, imported back as a clip,
 * matches every bone by name and, played in the view, poses the rig as the take did.
 */
import { readFileSync } from "node:fs";
import { expect, test, type Page } from "@playwright/test";

test.describe.configure({ timeout: 120_000 });

async function ready(page: Page): Promise<void> {
  await expect(page.locator('[data-state="ready"]')).toBeVisible({
    timeout: 60_000,
  });
  await page.waitForFunction(() => Boolean(window.__accmocap?.boneEnds()));
}

async function endsAt(page: Page, timeS: number): Promise<number[]> {
  await page.evaluate((t) => window.__accmocap?.playback.seek(t), timeS);
  await page.waitForTimeout(300); // a few animation frames
  return (await page.evaluate(
    () => window.__accmocap?.boneEnds() ?? null,
  )) as number[];
}

test("the take exports as BVH, comes back as a clip and plays the same poses", async ({
  page,
}) => {
  await page.goto("/demo");
  await page.getByRole("button", { name: "Open the demo" }).click();
  await expect(page).toHaveURL(/\/s\/[^/]+$/);
  await ready(page);

  const panel = page.getByTestId("export-panel");
  await panel.getByLabel("export format").selectOption("bvh");
  const downloading = page.waitForEvent("download");
  await panel.getByRole("button", { name: "Export" }).click();
  const download = await downloading;
  expect(download.suggestedFilename()).toMatch(/\.bvh$/);
  const path = await download.path();
  const text = readFileSync(path, "utf8");
  expect(text.startsWith("HIERARCHY\nROOT Hips")).toBe(true);
  expect(text).toContain("Frame Time: 0.016666666667");
  await expect(page.getByTestId("export-status")).toContainText("Downloaded");

  // the take's pose at 6 s, then the clip's
  const times = [4, 6, 8];
  const take = [];
  for (const t of times) take.push(await endsAt(page, t));

  await page.getByLabel("import a clip").setInputFiles(path);
  await expect(page.getByTestId("clip-status")).toContainText(
    "5 of 5 bones matched by name",
    {
      timeout: 20_000,
    },
  );
  await ready(page);
  await page.getByRole("button", { name: "Play in the view" }).click();
  await expect(
    page.getByRole("button", { name: "Show the take" }),
  ).toBeVisible();
  await expect(page.getByLabel("clip joint for right_forearm")).toHaveValue(
    "RightForeArm",
  );
  for (let k = 0; k < times.length; k++) {
    const clip = await endsAt(page, times[k] as number);
    const worst = Math.max(
      ...clip.map((v, i) => Math.abs(v - (take[k]?.[i] ?? NaN))),
    );
    expect(worst).toBeLessThan(0.01); // metres, every bone's end
  }
  // beside the take: the take's rig shows the take again (the clip plays on a second rig)
  await page.getByLabel("beside the take (green), not instead of it").check();
  const besideEnds = await endsAt(page, 6);
  expect(
    Math.max(...besideEnds.map((v, i) => Math.abs(v - (take[1]?.[i] ?? NaN)))),
  ).toBeLessThan(1e-6);
  await page.getByLabel("beside the take (green), not instead of it").uncheck();
  // and a bone mapped away from its joint stays at rest
  await page.getByLabel("clip joint for right_forearm").selectOption("");
  const moved = await endsAt(page, 6);
  expect(
    Math.abs((moved[6] as number) - (take[1]?.[6] as number)),
  ).toBeGreaterThan(0.001);
});
