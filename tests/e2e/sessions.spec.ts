/**
 * Lists (issue 12, item 3), in a real Chromium against `accmocap serve`: the visitor's sessions
 * on /sessions and the home page (name, takes, last change; open, rename, delete, most recent
 * first), one demo per visitor unless they ask for another, and recordings that open in a
 * session, rename and delete; the Takes panel's uploads, and one the user leaves mid-way.
 */
import { readFileSync } from "node:fs";
import { join } from "node:path";
import { expect, test, type Route } from "@playwright/test";
import { workspaceOf } from "./workspace";

test.describe.configure({ timeout: 90_000 });

test("the visitor’s sessions are listed, renamed and deleted, with one demo unless asked", async ({
  page,
}) => {
  await page.goto("/demo");
  await page.getByRole("button", { name: "Open the demo" }).click();
  await expect(page).toHaveURL(/\/s\/[^/]+$/);
  const first = new URL(page.url()).pathname;

  // the demo again: the same session, not another invisible copy
  await page.goto("/demo");
  await page.getByRole("button", { name: "Open your demo session" }).click();
  await expect(page).toHaveURL(/\/s\/[^/]+$/);
  // (found in the workspace's list, so through the workspace's own edit link to it)
  const sessionId = async (path: string) =>
    (await (await page.request.get(`/api${path}`)).json()).id;
  expect(await sessionId(new URL(page.url()).pathname)).toBe(await sessionId(first));

  await page.goto("/sessions");
  const rows = page.getByTestId("sessions").locator("tbody tr");
  await expect(rows).toHaveCount(1);
  await expect(rows.first()).toContainText(
    "Demo: mounting calibration, then an arm wave",
  );
  await expect(rows.first().locator("td").nth(1)).toHaveText("2"); // two takes

  // rename it; the new name is what the server keeps
  await rows.first().getByRole("button", { name: "Rename" }).click();
  await page
    .getByRole("textbox", { name: /new name of/ })
    .fill("My first demo");
  await page.getByRole("button", { name: "Save" }).click();
  await expect(rows.first()).toContainText("My first demo");
  await page.reload();
  await expect(page.getByTestId("sessions")).toContainText("My first demo");

  // asking for another copy makes one, listed first (most recent)
  await page.goto("/demo");
  await page.getByRole("button", { name: "Make another copy" }).click();
  await expect(page).toHaveURL(/\/s\/[^/]+$/);
  expect(new URL(page.url()).pathname).not.toBe(first);
  await page.goto("/");
  const home = page.getByTestId("sessions").locator("tbody tr");
  await expect(home).toHaveCount(2);
  await expect(home.first()).toContainText("Demo: mounting calibration");
  await expect(home.nth(1)).toContainText("My first demo");

  // delete the renamed one: it leaves the list and its link answers with a sentence
  await home.nth(1).getByRole("button", { name: "Delete" }).click();
  await home
    .nth(1)
    .getByRole("button", { name: /Delete “My first demo” for good/ })
    .click();
  await expect(home).toHaveCount(1);
  await page.goto(first);
  await expect(page.getByRole("alert")).toContainText("unknown or was revoked");
});

test("a recording opens in a new session, is renamed and deleted from /recordings", async ({
  page,
}) => {
  // a recording of its own (the demo's are shared by every demo session)
  const wav = join(
    __dirname,
    "..",
    "..",
    "fixtures",
    "static_lowrate_8k",
    "recording.wav",
  );
  await page.goto("/upload");
  // the board, chosen once (a new one, kept on the server): every take uploaded here knows
  // its serials from it
  const board = page.getByRole("combobox", { name: "Board", exact: true });
  await board.selectOption({ label: "New board…" });
  await page.getByRole("textbox", { name: "Board name" }).fill("lists board");
  for (const p of ["s1", "s2", "s3", "s4", "s5"]) {
    await page
      .getByRole("textbox", { name: `Serial of ${p}` })
      .fill(`lists-${p}`);
  }
  await page.getByRole("button", { name: "Save board" }).click();
  await expect(board.locator("option:checked")).toHaveText("lists board");
  await page.getByRole("button", { name: "Choose files…" }).setInputFiles({
    name: "lists-test.wav",
    mimeType: "audio/wav",
    buffer: readFileSync(wav),
  });
  await expect(page.getByTestId("upload-text").first()).toHaveText("uploaded", {
    timeout: 30_000,
  });
  await expect(page.getByTestId("upload-board")).toHaveText(
    "board: lists board",
  );
  await page.reload(); // remembered for the next upload
  await expect(board.locator("option:checked")).toHaveText("lists board");
  await expect(page.getByTestId("board-summary")).toContainText("s5 lists-s5");

  await page.goto("/recordings");
  const row = page.locator("tbody tr", { hasText: "lists-test" });
  await expect(row).toHaveCount(1);
  await row.getByRole("button", { name: "Rename" }).click();
  await page
    .getByRole("textbox", { name: /new name of/ })
    .fill("Still take, renamed");
  await page.getByRole("button", { name: "Save" }).click();
  const renamed = page.locator("tbody tr", { hasText: "Still take, renamed" });
  await expect(renamed).toHaveCount(1);
  await page.reload();
  await expect(renamed).toHaveCount(1);

  await renamed.getByRole("button", { name: "Open in a new session" }).click();
  await expect(page).toHaveURL(/\/s\/[^/]+$/);
  await page.goto("/sessions");
  const listed = page.getByTestId("sessions").locator("tbody tr").first();
  await expect(listed).toContainText("Still take, renamed");
  await expect(listed.locator("td").nth(1)).toHaveText("1");

  await page.goto("/recordings");
  await renamed.getByRole("button", { name: "Delete" }).click();
  await renamed.getByRole("button", { name: "Delete for good" }).click();
  await expect(renamed).toHaveCount(0);
  await page.reload();
  await expect(
    page.locator("tbody tr", { hasText: "Still take, renamed" }),
  ).toHaveCount(0);
});

test("the session page's Takes panel uploads a WAV into the session, renames, reorders and removes it", async ({
  page,
}) => {
  const wav = join(
    __dirname,
    "..",
    "..",
    "fixtures",
    "static_lowrate_8k",
    "recording.wav",
  );
  // the takes' names come in one list of the session's recordings, not one request per take
  const readOneByOne = new Set<string>();
  page.on("request", (r) => {
    const m = new URL(r.url()).pathname.match(/^\/api\/s\/[^/]+\/recordings\/([^/]+)$/);
    if (m) readOneByOne.add(m[1]);
  });
  await page.goto("/demo");
  await page
    .getByRole("button", { name: /Open the demo|Open your demo session/ })
    .click();
  await expect(page).toHaveURL(/\/s\/[^/]+$/);
  const takes = page.getByTestId("takes");
  await expect(takes.locator(".take-row")).toHaveCount(2);
  for (const row of await takes.locator(".take-row").all()) {
    await expect(row).not.toContainText("a recording"); // its name has come
  }
  expect(readOneByOne.size).toBeLessThanOrEqual(1); // at most the played take's status

  // a file that is not a WAV is refused with the reason, before anything is sent
  await takes
    .getByRole("button", { name: "Upload a WAV here" })
    .setInputFiles({
      name: "notes.txt",
      mimeType: "text/plain",
      buffer: Buffer.from("not audio at all"),
    });
  await expect(takes.getByRole("alert")).toContainText(
    "notes.txt is not a WAV file",
  );
  await expect(takes.locator(".take-row")).toHaveCount(2);

  // upload here, as a motion take: it joins the session without leaving the page
  await takes
    .getByRole("combobox", { name: "role of the added take" })
    .selectOption("motion");
  await takes
    .getByRole("button", { name: "Upload a WAV here" })
    .setInputFiles({
      name: "takes-here.wav",
      mimeType: "audio/wav",
      buffer: readFileSync(wav),
    });
  await expect(takes.getByRole("alert")).toHaveCount(0);
  await expect(takes.getByRole("status")).toContainText(
    "Uploaded and added to this session",
    { timeout: 30_000 },
  );
  await expect(takes.locator(".take-row")).toHaveCount(3);
  await expect(
    takes.getByRole("button", { name: "Upload a WAV here" }),
  ).toBeEnabled(); // done: the next one may go
  await expect(
    takes.getByRole("combobox", { name: "role of takes-here.wav" }),
  ).toHaveValue("motion");

  // rename it (the recording's own name) and move it to the top
  await takes.getByRole("button", { name: "rename takes-here.wav" }).click();
  await takes
    .getByRole("textbox", { name: "new name of takes-here.wav" })
    .fill("Take from the panel");
  await takes.getByRole("button", { name: "Save name" }).click();
  await expect(takes.locator(".take-row").nth(2)).toContainText(
    "Take from the panel",
  );
  await takes
    .getByRole("button", { name: "move Take from the panel up" })
    .click();
  await takes
    .getByRole("button", { name: "move Take from the panel up" })
    .click();
  await expect(takes.locator(".take-row").first()).toContainText(
    "Take from the panel",
  );
  await expect(page.getByText("Unsaved changes…")).toHaveCount(0, {
    timeout: 10_000,
  });
  await expect(page.getByText("All changes saved").first()).toBeVisible();
  await takes.screenshot({
    path: join(__dirname, "..", "..", "test-results", "screenshots", "takes-panel.png"),
  });

  // everything is kept across a reload: the take, its place, role and name
  await page.reload();
  const kept = page.getByTestId("takes");
  await expect(kept.locator(".take-row")).toHaveCount(3);
  await expect(kept.locator(".take-row").first()).toContainText(
    "Take from the panel",
  );
  await expect(
    kept.getByRole("combobox", { name: "role of Take from the panel" }),
  ).toHaveValue("motion");

  // removed from the session (the recording stays in the workspace)
  await kept
    .getByRole("button", { name: "remove Take from the panel from the session" })
    .click();
  await expect(kept.locator(".take-row")).toHaveCount(2);
  await expect(
    kept.getByRole("combobox", { name: "recording to add" }).locator("option", {
      hasText: "Take from the panel",
    }),
  ).toHaveCount(1);
});

test("an upload still in flight when the user leaves the session page is cancelled and deleted on the server", async ({
  page,
}) => {
  const wav = readFileSync(
    join(__dirname, "..", "..", "fixtures", "static_lowrate_8k", "recording.wav"),
  );
  await page.goto("/");
  // the app renders once the browser holds its workspace
  await expect(page.getByRole("navigation", { name: "Main" })).toBeVisible();
  const ws = await workspaceOf(page);
  const made = await (
    await page.request.post(`${ws}/sessions`, {
      data: { document: { name: "Leaving mid-upload" } },
    })
  ).json();
  // the bytes never arrive: every PATCH is held until the page gives up on it
  const held: Route[] = [];
  await page.route(/\/api\/[ws]\/[^/]+\/uploads\/[^/]+$/, (route) => {
    if (route.request().method() === "PATCH") held.push(route);
    else void route.continue();
  });

  const startUpload = async (name: string): Promise<string> => {
    await page.goto(`/s/${made.edit_token}`);
    const takes = page.getByTestId("takes");
    const created = page.waitForResponse(
      (r) => r.request().method() === "POST" && /\/uploads$/.test(new URL(r.url()).pathname),
    );
    await takes
      .getByRole("button", { name: "Upload a WAV here" })
      .setInputFiles({ name, mimeType: "audio/wav", buffer: wav });
    const location = (await created).headers()["location"];
    expect(location).toBeTruthy();
    await expect(takes.getByRole("status")).toContainText("uploading");
    // one upload at a time: the chooser is disabled while this one is under way
    await expect(
      takes.getByRole("button", { name: "Upload a WAV here" }),
    ).toBeDisabled();
    const url = new URL(location, page.url()).pathname;
    expect((await page.request.get(url)).status()).toBe(200); // there, unfinished
    return url;
  };
  const gone = async (url: string) =>
    expect
      .poll(async () => (await page.request.get(url)).status(), { timeout: 10_000 })
      .toBe(404);

  // 1. away inside the app (the panel unmounts): aborted, then terminated on the server
  const first = await startUpload("left-by-link.wav");
  await page.getByRole("navigation", { name: "Main" }).getByRole("link", { name: "Sessions" }).click();
  await expect(page).toHaveURL(/\/sessions$/);
  await gone(first);

  // 2. the page itself goes (a new address, a closed tab): terminated by a keepalive request
  const second = await startUpload("left-by-address.wav");
  await page.goto("/recordings");
  await gone(second);

  // neither became a recording, nor a take of the session
  for (const r of held) await r.abort().catch(() => undefined);
  const recordings = (await (await page.request.get(`${ws}/recordings`)).json()).items;
  expect(recordings.map((r: { name: string }) => r.name)).not.toContain("left-by-link.wav");
  expect(recordings).toHaveLength(0);
  const session = await (await page.request.get(`/api/s/${made.edit_token}`)).json();
  expect(session.document.takes).toHaveLength(0);
});

test("someone given only the edit link adds a take from the Takes panel and renames it, and the owner plays it", async ({
  page,
  browser,
}) => {
  const wav = readFileSync(
    join(__dirname, "..", "..", "fixtures", "static_lowrate_8k", "recording.wav"),
  );
  await page.goto("/");
  await expect(page.getByRole("navigation", { name: "Main" })).toBeVisible();
  const ws = await workspaceOf(page);
  const made = await (
    await page.request.post(`${ws}/sessions`, {
      data: { document: { name: "Shared by its edit link" } },
    })
  ).json();

  // a colleague's browser: its own workspace, and only the session's edit link
  const guest = await browser.newContext();
  try {
    const gpage = await guest.newPage();
    await gpage.goto(`/s/${made.edit_token}`);
    const takes = gpage.getByTestId("takes");
    await expect(takes).toBeVisible({ timeout: 20_000 });
    const guestWs = await workspaceOf(gpage);
    expect(guestWs).not.toBe(ws);
    await takes
      .getByRole("button", { name: "Upload a WAV here" })
      .setInputFiles({ name: "guest-take.wav", mimeType: "audio/wav", buffer: wav });
    await expect(takes.getByRole("status")).toContainText(
      "Uploaded and added to this session",
      { timeout: 30_000 },
    );
    await expect(takes.locator(".take-row")).toHaveCount(1);
    await expect(gpage.locator('[data-save-state="saved"]')).toBeVisible({ timeout: 10_000 });
    // the take is in the session's workspace, not the guest browser's own
    const guestOwn = (await (await gpage.request.get(`${guestWs}/recordings`)).json()).items;
    expect(guestOwn).toHaveLength(0);
    // and the panel offers the session's workspace's recordings, where it now is
    const listed = (
      await (await gpage.request.get(`/api/s/${made.edit_token}/workspace/recordings`)).json()
    ).items;
    expect(listed.map((r: { name: string }) => r.name)).toEqual(["guest-take.wav"]);
    // and renames it through the edit link (it answered "no recording … here" from the
    // guest's own workspace)
    await takes.getByRole("button", { name: "rename guest-take.wav" }).click();
    await takes
      .getByRole("textbox", { name: "new name of guest-take.wav" })
      .fill("guest-take, renamed");
    await takes.getByRole("button", { name: "Save name" }).click();
    await expect(takes.locator(".take-row").first()).toContainText("guest-take, renamed");
    await expect(takes.getByRole("alert")).toHaveCount(0);
  } finally {
    await guest.close();
  }

  // the owner opens the session: the guest's take is there and plays (not a missing recording)
  const owned = (await (await page.request.get(`${ws}/recordings`)).json()).items;
  expect(owned.map((r: { name: string }) => r.name)).toEqual(["guest-take, renamed"]);
  const recordingGets: number[] = [];
  page.on("response", (r) => {
    if (/\/recordings\/[^/]+(\/|$)/.test(new URL(r.url()).pathname)) recordingGets.push(r.status());
  });
  await page.goto(`/s/${made.edit_token}`);
  await expect(page.locator('[data-state="ready"]')).toBeVisible({ timeout: 30_000 });
  await expect(page.getByTestId("takes")).toContainText("guest-take, renamed (playing)");
  // decoded and read: the only thing the page asks for is the board (the fixture names no
  // sensors), where the bug answered "no recording … it may have been deleted"
  await expect(page.getByRole("alert")).toHaveCount(1);
  await expect(page.getByRole("alert")).toContainText("does not say which sensors made it");
  await expect(page.getByText(/no recording/)).toHaveCount(0);
  expect(recordingGets.length).toBeGreaterThan(0);
  expect(recordingGets).not.toContain(404);
  const status = await (
    await page.request.get(`/api/s/${made.view_token}/recordings/${owned[0].id}`)
  ).json();
  expect(status.status).toBe("done"); // a view link's holder reaches it too
});

test("a session whose listed edit link was revoked is listed without it until a new one is made", async ({
  page,
}) => {
  await page.goto("/");
  // the app renders once the browser holds its workspace
  await expect(page.getByRole("navigation", { name: "Main" })).toBeVisible();
  const ws = await workspaceOf(page);
  const made = await (
    await page.request.post(`${ws}/sessions`, {
      data: { document: { name: "Revoked from the list" } },
    })
  ).json();
  await page.goto("/sessions");
  const row = page.locator('tr[data-session-name="Revoked from the list"]');
  const listed = await row.getByRole("link", { name: "Open" }).getAttribute("href");
  // someone revokes the workspace's link (from the session's links)
  const links = (await (await page.request.get(`/api/s/${made.edit_token}/links`)).json()).items;
  const workspaceLink = links.find((l: { label: string }) => l.label === "workspace");
  expect(
    (await page.request.delete(`/api/s/${made.edit_token}/links/${workspaceLink.id}`)).status(),
  ).toBe(204);

  await page.reload();
  await expect(row.getByRole("link")).toHaveCount(0); // no link handed out again
  await expect(row).toContainText("Its edit link from this list was revoked");
  expect((await page.request.get(`/api${listed}`)).status()).toBe(404);

  await row.getByRole("button", { name: "Make a new edit link" }).click();
  await row.getByRole("link", { name: "Open" }).click();
  await expect(page).toHaveURL(/\/s\/[^/]+$/);
  expect(new URL(page.url()).pathname).not.toBe(listed);
  await expect(page.getByTestId("takes")).toBeVisible();
  expect((await page.request.get(`/api${listed}`)).status()).toBe(404); // still revoked
});

test("a workspace link cut short is refused with a sentence, and the browser keeps its own workspace", async ({
  page,
}) => {
  await page.goto("/");
  await expect(page.getByRole("navigation", { name: "Main" })).toBeVisible();
  const mine = await workspaceOf(page);
  await page.request.post(`${mine}/sessions`, { data: { document: { name: "Mine, kept" } } });
  const token = mine.split("/api/w/")[1];
  await page.goto(`/w/${token.slice(0, 30)}`); // what a chat window left of the link
  await expect(page).toHaveURL(/\/recordings$/);
  await expect(page.getByText("The workspace link you opened is unknown to this server")).toBeVisible();
  expect(await workspaceOf(page)).toBe(mine);
  await page.goto("/sessions");
  await expect(page.getByTestId("sessions")).toContainText("Mine, kept");
  // a whole link of another workspace is taken
  const other = (await (await page.request.post("/api/workspaces", { data: {} })).json()).token;
  await page.goto(`/w/${other}`);
  await expect(page).toHaveURL(/\/recordings$/);
  await expect(page.getByText("The workspace link you opened is unknown")).toHaveCount(0);
  expect(await workspaceOf(page)).toBe(`/api/w/${other}`);
});

test("the workspace link is copied, or the page says how to copy it by hand", async ({
  page,
  context,
}) => {
  await context.grantPermissions(["clipboard-read", "clipboard-write"]);
  await page.goto("/recordings");
  const link = await page.getByTestId("workspace-link").locator("code").textContent();
  expect(link).toMatch(/\/w\/[A-Za-z0-9_-]{16,}$/);
  await page.getByRole("button", { name: "Copy the workspace link" }).click();
  await expect(page.getByTestId("workspace-link-copied")).toContainText("Copied");
  expect(await page.evaluate(() => navigator.clipboard.readText())).toBe(link);
  // a server reached over plain http on a LAN address gives the page no clipboard: it said
  // nothing before, now it says to select the link
  await page.evaluate(() =>
    Object.defineProperty(navigator, "clipboard", { value: undefined, configurable: true }),
  );
  await page.getByRole("button", { name: "Copy the workspace link" }).click();
  await expect(page.getByTestId("workspace-link-copied")).toContainText(
    "select the link above and copy it",
  );
});
