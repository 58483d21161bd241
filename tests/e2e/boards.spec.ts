/**
 * Boards (issue 12, item 1) in a real Chromium against `accmocap serve`: a board made and picked
 * on /upload once; a take uploaded there knows its serials from it, so its session plays without
 * any serial prompt. The board is on the server: the session page finds it in its chooser, and
 * the chooser offers serials typed before boards existed once, as a new board.
 */
import { mkdirSync, readFileSync } from "node:fs";
import { join } from "node:path";
import { expect, test, type Page } from "@playwright/test";
import { workspaceOf } from "./workspace";

test.describe.configure({ timeout: 120_000 });

const IDENTITY = {
  offset_fs: [0, 0, 0],
  matrix_g_per_fs: [
    [1, 0, 0],
    [0, 1, 0],
    [0, 0, 1],
  ],
};

test("a board picked on /upload gives the take its serials: it plays without a serial prompt", async ({
  page,
  request,
}) => {
  const tag = `b${Date.now()}`;
  const serials = ["s1", "s2", "s3", "s4", "s5"].map((p) => `${tag}-${p}`);
  await page.goto("/upload");
  const board = page.getByRole("combobox", { name: "Board", exact: true });
  await board.selectOption({ label: "New board…" });
  await page.getByRole("textbox", { name: "Board name" }).fill(`Board ${tag}`);
  for (const [k, p] of ["s1", "s2", "s3", "s4", "s5"].entries()) {
    await page
      .getByRole("textbox", { name: `Serial of ${p}` })
      .fill(serials[k] as string);
  }
  await page.getByRole("button", { name: "Save board" }).click();
  await expect(board.locator("option:checked")).toHaveText(`Board ${tag}`);
  await expect(page.getByTestId("board-summary")).toContainText(
    "0 of 5 range calibrated",
  );

  // the sensors were range calibrated before (in another session, say): kept per serial
  const ws = await workspaceOf(page);
  for (const serial of serials) {
    const r = await request.post(`${ws}/sensors/${serial}/range-calibration`, {
      data: { calibration: IDENTITY },
    });
    expect(r.status()).toBe(201);
  }
  await page.reload(); // the choice is remembered; the board now knows its ranges
  await expect(board.locator("option:checked")).toHaveText(`Board ${tag}`);
  await expect(page.getByTestId("board-summary")).toContainText(
    "5 of 5 range calibrated",
  );

  const wav = join(
    __dirname,
    "..",
    "..",
    "fixtures",
    "wave_laptop_22k",
    "recording.wav",
  );
  await page.getByRole("button", { name: "Choose files…" }).setInputFiles({
    name: `${tag}.wav`,
    mimeType: "audio/wav",
    buffer: readFileSync(wav),
  });
  await expect(page.getByTestId("upload-text").first()).toHaveText("uploaded", {
    timeout: 60_000,
  });
  await expect(page.getByTestId("upload-board")).toHaveText(
    `board: Board ${tag}`,
  );
  await expect(page.getByTestId("decode-text").first()).toContainText(
    "recordings",
    {
      timeout: 60_000,
    },
  );

  await page.goto("/recordings");
  await page
    .locator("tbody tr", { hasText: tag })
    .getByRole("button", { name: "Open in a new session" })
    .click();
  await expect(page).toHaveURL(/\/s\/[^/]+$/);
  await expect(page.locator('[data-state="ready"]')).toBeVisible({
    timeout: 60_000,
  });
  await expect(page.getByTestId("take-blocked")).toHaveCount(0);
  await expect(page.getByText(/no serial/)).toHaveCount(0);
  await page.getByRole("button", { name: "Play" }).click();
  await expect
    .poll(() => page.evaluate(() => window.__accmocap?.playback.time ?? 0), {
      timeout: 10_000,
    })
    .toBeGreaterThan(0.5);
  // the session page's chooser reaches the same board (it is on the server, not in /upload)
  await expect(
    page
      .getByRole("combobox", { name: "Board", exact: true })
      .getByRole("option", { name: `Board ${tag}` }),
  ).toHaveCount(1);
});

test("serials typed before boards existed are offered once as a new board", async ({
  page,
}) => {
  await page.goto("/upload");
  await page.evaluate(() =>
    localStorage.setItem(
      "accmocap.board.serials",
      JSON.stringify({
        s1: "old-1",
        s2: "old-2",
        s3: "old-3",
        s4: "old-4",
        s5: "old-5",
      }),
    ),
  );
  await page.reload();
  await expect(page.getByTestId("board-legacy")).toContainText(
    "old-1, old-2, old-3",
  );
  await page.getByRole("button", { name: "Make them a board" }).click();
  await expect(page.getByRole("textbox", { name: "Serial of s4" })).toHaveValue(
    "old-4",
  );
  await page
    .getByRole("textbox", { name: "Board name" })
    .fill("From before boards");
  await page.getByRole("button", { name: "Save board" }).click();
  const board = page.getByRole("combobox", { name: "Board", exact: true });
  await expect(board.locator("option:checked")).toHaveText(
    "From before boards",
  );
  await page.reload();
  await expect(page.getByTestId("board-legacy")).toHaveCount(0); // offered once
  await expect(page.getByTestId("board-summary")).toContainText("s5 old-5");
});

test("someone given only the edit link chooses the board of the take they added, and it plays", async ({
  page,
  browser,
}) => {
  const tag = `g${Date.now()}`;
  const positions = ["s1", "s2", "s3", "s4", "s5"];
  await page.goto("/");
  await expect(page.getByRole("navigation", { name: "Main" })).toBeVisible();
  // the owner's workspace: a board, its sensors range calibrated, a session without a board
  const ws = await workspaceOf(page);
  const sensors = Object.fromEntries(positions.map((p) => [p, `${tag}-${p}`]));
  const board = await (
    await page.request.post(`${ws}/boards`, {
      data: { name: `Owner board ${tag}`, sensors },
    })
  ).json();
  for (const serial of Object.values(sensors)) {
    const r = await page.request.post(
      `${ws}/sensors/${serial}/range-calibration`,
      {
        data: { calibration: IDENTITY },
      },
    );
    expect(r.status()).toBe(201);
  }
  const made = await (
    await page.request.post(`${ws}/sessions`, {
      data: { document: { name: "Board by link" } },
    })
  ).json();
  const edit = made.edit_token as string;

  // a colleague's browser: its own workspace, and only the session's edit link
  const guest = await browser.newContext();
  try {
    const gpage = await guest.newPage();
    const boardCalls: string[] = [];
    gpage.on("request", (r) => {
      const path = new URL(r.url()).pathname;
      if (/\/boards(\/|$)|\/board$/.test(path))
        boardCalls.push(`${r.method()} ${path}`);
    });
    await gpage.goto(`/s/${edit}`);
    const takes = gpage.getByTestId("takes");
    await expect(takes).toBeVisible({ timeout: 20_000 });
    const guestWs = await workspaceOf(gpage);
    expect(guestWs).not.toBe(ws);
    // the session's chooser lists the owner's board (through the link)
    await expect(
      gpage
        .getByRole("combobox", { name: "Board", exact: true })
        .getByRole("option", {
          name: `Owner board ${tag}`,
        }),
    ).toHaveCount(1);
    await takes
      .getByRole("button", { name: "Upload a WAV here" })
      .setInputFiles({
        name: "guest-take.wav",
        mimeType: "audio/wav",
        buffer: readFileSync(
          join(
            __dirname,
            "..",
            "..",
            "fixtures",
            "wave_laptop_22k",
            "recording.wav",
          ),
        ),
      });
    await expect(takes.getByRole("status")).toContainText(
      "Uploaded and added to this session",
      {
        timeout: 30_000,
      },
    );
    await expect(gpage.locator('[data-save-state="saved"]')).toBeVisible({
      timeout: 10_000,
    });
    await takes.getByRole("button", { name: "Switch to this take" }).click();
    // the take names no sensors: the page asks for its board
    await expect(gpage.getByTestId("take-blocked")).toContainText(
      "does not say which sensors made it",
      { timeout: 60_000 },
    );
    const set = gpage.waitForResponse(
      (r) =>
        r.request().method() === "PUT" &&
        /\/board$/.test(new URL(r.url()).pathname),
    );
    const chooser = takes.getByRole("combobox", {
      name: "board of guest-take.wav",
    });
    await expect(chooser.locator("option:checked")).toHaveText("no board");
    await chooser.selectOption({ label: `Owner board ${tag}` });
    const answer = await set;
    expect(answer.status()).toBe(200);
    const recId = (await answer.json()).id as string;
    expect(new URL(answer.url()).pathname).toBe(
      `/api/s/${edit}/workspace/recordings/${recId}/board`,
    );
    // opened again with the board's serials and ranges: no prompt, and it plays
    await expect(gpage.locator('[data-state="ready"]')).toBeVisible({
      timeout: 60_000,
    });
    await expect(gpage.getByTestId("take-blocked")).toHaveCount(0);
    await expect(gpage.getByRole("alert")).toHaveCount(0);
    await expect(
      gpage
        .getByTestId("takes")
        .getByRole("combobox", { name: "board of guest-take.wav" })
        .locator("option:checked"),
    ).toHaveText(`Owner board ${tag}`);
    await gpage.getByRole("button", { name: "Play" }).click();
    await expect
      .poll(() => gpage.evaluate(() => window.__accmocap?.playback.time ?? 0), {
        timeout: 10_000,
      })
      .toBeGreaterThan(0.5);
    // back to no board, then the session's board chosen instead: the save gives it to the
    // take (it had none), and the take's own chooser shows it
    const takeBoard = () =>
      gpage
        .getByTestId("takes")
        .getByRole("combobox", { name: "board of guest-take.wav" });
    await takeBoard().selectOption({ label: "no board" });
    await expect(gpage.getByTestId("take-blocked")).toContainText(
      "does not say which sensors made it",
      { timeout: 60_000 },
    );
    await gpage
      .getByRole("combobox", { name: "Board", exact: true })
      .selectOption({ label: `Owner board ${tag}` });
    await expect(takeBoard().locator("option:checked")).toHaveText(
      `Owner board ${tag}`,
      {
        timeout: 60_000,
      },
    );
    await expect(gpage.locator('[data-state="ready"]')).toBeVisible();
    await expect(gpage.getByTestId("take-blocked")).toHaveCount(0);
    // nothing about boards went to the guest's own workspace
    expect(boardCalls.length).toBeGreaterThan(0);
    expect(boardCalls.filter((c) => c.includes("/api/w/"))).toEqual([]);
  } finally {
    await guest.close();
  }
  // the owner's workspace: the guest's take, made with the owner's board
  const owned = (await (await page.request.get(`${ws}/recordings`)).json())
    .items;
  expect(
    owned.map((r: { name: string; board_id: string }) => [r.name, r.board_id]),
  ).toEqual([["guest-take.wav", board.id]]);
});

test("someone given only the edit link makes a board and edits it, in the session's workspace", async ({
  page,
  browser,
}) => {
  const tag = `n${Date.now()}`;
  await page.goto("/");
  await expect(page.getByRole("navigation", { name: "Main" })).toBeVisible();
  const ws = await workspaceOf(page);
  const made = await (
    await page.request.post(`${ws}/sessions`, {
      data: { document: { name: "New board by link" } },
    })
  ).json();
  const edit = made.edit_token as string;

  const guest = await browser.newContext();
  try {
    const gpage = await guest.newPage();
    const boardCalls: string[] = [];
    gpage.on("response", (r) => {
      const path = new URL(r.url()).pathname;
      if (/\/boards(\/|$)/.test(path))
        boardCalls.push(`${r.request().method()} ${r.status()} ${path}`);
    });
    await gpage.goto(`/s/${edit}`);
    await expect(gpage.getByTestId("takes")).toBeVisible({ timeout: 20_000 });
    const guestWs = await workspaceOf(gpage);
    expect(guestWs).not.toBe(ws);
    const chooser = gpage.getByRole("combobox", { name: "Board", exact: true });
    const problem = gpage.locator('[data-error-for="board"]');

    // New board…: made in the session's workspace, and chosen for the session
    await chooser.selectOption({ label: "New board…" });
    const form = gpage.getByRole("form", { name: "New board" });
    await form.getByLabel("Board name").fill(`Guest board ${tag}`);
    for (const p of ["s1", "s2", "s3", "s4", "s5"])
      await form.getByLabel(`Serial of ${p}`).fill(`${tag}-${p}`);
    await form.getByRole("button", { name: "Save board" }).click();
    await expect(form).toHaveCount(0);
    await expect(problem).toHaveCount(0);
    await expect(chooser.locator("option:checked")).toHaveText(`Guest board ${tag}`);
    await expect(gpage.getByTestId("board-summary")).toContainText(`s5 ${tag}-s5`);
    await expect(gpage.locator('[data-save-state="saved"]')).toBeVisible({ timeout: 10_000 });

    // Edit board: renamed and a serial changed, through the link
    await gpage.getByRole("button", { name: "Edit board" }).click();
    const editForm = gpage.getByRole("form", { name: "Edit board" });
    await editForm.getByLabel("Board name").fill(`Guest board ${tag} v2`);
    await editForm.getByLabel("Serial of s5").fill(`${tag}-new5`);
    await editForm.getByRole("button", { name: "Save board" }).click();
    await expect(editForm).toHaveCount(0);
    await expect(problem).toHaveCount(0);
    await expect(chooser.locator("option:checked")).toHaveText(`Guest board ${tag} v2`);
    await expect(gpage.getByTestId("board-summary")).toContainText(`s5 ${tag}-new5`);

    // both through the edit link; nothing about boards went to the guest's own workspace
    const id = (
      (await (await page.request.get(`${ws}/boards`)).json()).items as { id: string }[]
    )[0]?.id;
    expect(boardCalls).toContain(`POST 201 /api/s/${edit}/workspace/boards`);
    expect(boardCalls).toContain(`PATCH 200 /api/s/${edit}/workspace/boards/${id}`);
    expect(boardCalls.filter((c) => c.includes("/api/w/"))).toEqual([]);
    const guestOwn = (await (await gpage.request.get(`${guestWs}/boards`)).json()).items;
    expect(guestOwn).toEqual([]);
  } finally {
    await guest.close();
  }
  // the owner's workspace has the board as the guest left it, and the session names it
  const owned = (await (await page.request.get(`${ws}/boards`)).json()).items;
  expect(owned.map((b: { name: string }) => b.name)).toEqual([`Guest board ${tag} v2`]);
  expect(owned[0].sensors.s5).toBe(`${tag}-new5`);
  expect(owned[0].sensors.s1).toBe(`${tag}-s1`);
  const doc = (await (await page.request.get(`/api/s/${made.view_token}`)).json()).document;
  expect(doc.board).toBe(owned[0].id);
});

test("the wizard, opened by an edit link alone, offers the session's sweeps and uploads one into it", async ({
  page,
  browser,
}) => {
  const tag = `c${Date.now()}`;
  const wav = readFileSync(
    join(__dirname, "..", "..", "fixtures", "wave_laptop_22k", "recording.wav"),
  );
  await page.goto("/");
  await expect(page.getByRole("navigation", { name: "Main" })).toBeVisible();
  const ws = await workspaceOf(page);
  const sensors = Object.fromEntries(
    ["s1", "s2", "s3", "s4", "s5"].map((p) => [p, `${tag}-${p}`]),
  );
  const board = await (
    await page.request.post(`${ws}/boards`, { data: { name: `Board ${tag}`, sensors } })
  ).json();
  // the board's sweep of another session: in the workspace, not in this session
  const theirs = await (
    await page.request.post(
      `${ws}/recordings?name=${tag}-old-sweep.wav&board=${board.id}`,
      { data: wav, headers: { "Content-Type": "audio/wav" } },
    )
  ).json();
  await expect
    .poll(
      async () =>
        (await (await page.request.get(`${ws}/recordings/${theirs.id}`)).json()).status,
      { timeout: 60_000 },
    )
    .toBe("done");
  const made = await (
    await page.request.post(`${ws}/sessions`, {
      data: { document: { name: "Sweeps by link", board: board.id } },
    })
  ).json();
  const edit = made.edit_token as string;
  const sweep = (p: Page) => p.getByRole("combobox", { name: "Sweep" });

  // the workspace's holder (its own edit link) is offered the board's sweep of any session
  await page.goto(`/s/${edit}/calibrate`);
  await expect(page.getByTestId("calibrate")).toBeVisible({ timeout: 20_000 });
  await expect(sweep(page).locator("option:checked")).toHaveText(`${tag}-old-sweep.wav`);
  await expect(page.getByTestId("sweep-by-link")).toHaveCount(0);

  const guest = await browser.newContext();
  try {
    const gpage = await guest.newPage();
    const calls: string[] = [];
    gpage.on("response", (r) => {
      const path = new URL(r.url()).pathname;
      if (/\/(recordings|uploads|range-calibration)(\/|$)/.test(path))
        calls.push(`${r.status()} ${path}`);
    });
    await gpage.goto(`/s/${edit}/calibrate`);
    await expect(gpage.getByTestId("calibrate")).toBeVisible({ timeout: 20_000 });
    const guestWs = await workspaceOf(gpage);
    expect(guestWs).not.toBe(ws);
    // only the session's takes (none yet), and one sentence saying how to bring a sweep in
    await expect(sweep(gpage).locator("option")).toHaveText(["no sweep in this session yet"]);
    const byLink = gpage.getByTestId("sweep-by-link");
    await expect(byLink).toContainText(
      "This edit link reaches this session’s takes only (not the board’s sweep in another session): upload a sweep into this session to compute from it.",
    );
    await gpage
      .getByLabel("Upload a sweep (into this session)")
      .setInputFiles({ name: "guest-sweep.wav", mimeType: "audio/wav", buffer: wav });
    await expect(byLink.getByRole("status")).toContainText(
      "Uploaded into this session as its sweep",
      { timeout: 30_000 },
    );
    await expect(sweep(gpage).locator("option:checked")).toHaveText("guest-sweep.wav");
    await expect(
      sweep(gpage).locator('optgroup[label="Sweeps"] option'),
    ).toHaveText(["guest-sweep.wav"]);
    await expect(gpage.locator('[data-save-state="saved"]')).toBeVisible({ timeout: 10_000 });
    const shots = join(__dirname, "..", "..", "test-results", "screenshots");
    mkdirSync(shots, { recursive: true });
    await byLink.locator("xpath=..").screenshot({ path: join(shots, "wizard-sweep-by-link.png") });
    // computed through the link from the session's sweep: an answer about the sweep itself.
    // This sweep is fixtures/wave_laptop_22k (a wave of the arm, not a turn through every
    // orientation: `accmocap calibrate-range` refuses it, exit 2): the refusal's own sentence
    // beside s1, no range kept, and none shown; never "no recording" or a 404
    await gpage.getByRole("button", { name: "Compute every sensor from this sweep" }).click();
    await expect(gpage.locator('[data-error-for="range:s1"]')).toHaveText(
      "sensor 1's readings do not lie on an ellipsoid: the sweep covered too few orientations; turn it slowly through all of them, upside down too",
      { timeout: 60_000 },
    );
    await expect(gpage.getByTestId("range-hint")).toHaveText("0 of 5 sensors range-calibrated.");
    await expect(gpage.getByText(/^range calibrated/)).toHaveCount(0);
    await expect(gpage.getByText("no range calibration", { exact: true })).toHaveCount(5);
    expect(calls.filter((c) => c.includes("/api/w/"))).toEqual([]);
    expect(calls).toContain(`201 /api/s/${edit}/uploads`);
    const guestOwn = (await (await gpage.request.get(`${guestWs}/recordings`)).json()).items;
    expect(guestOwn).toEqual([]);
  } finally {
    await guest.close();
  }
  // the sweep is in the owner's workspace, with the board, and the session holds it as its sweep
  const owned = (await (await page.request.get(`${ws}/recordings`)).json()).items as {
    id: string;
    name: string;
    board_id: string;
  }[];
  const added = owned.find((r) => r.name === "guest-sweep.wav");
  expect(added?.board_id).toBe(board.id);
  const doc = (await (await page.request.get(`/api/s/${made.view_token}`)).json()).document;
  expect(doc.takes).toEqual([{ recording_id: added?.id, role: "range_sweep" }]);
});
