import { expect, test } from '@playwright/test';
import { newWorkspace } from './workspace';

test('the home page names the product and says the server is ok', async ({ page }) => {
  await page.goto('/');
  await expect(page).toHaveTitle('accmocap');
  await expect(page.getByRole('heading', { level: 1, name: 'accmocap' })).toBeVisible();
  await expect(
    page.getByRole('navigation', { name: 'Main' }).getByRole('link', { name: 'Home' }),
  ).toBeVisible();
  // The line comes from a real GET /api/health against `accmocap serve`.
  await expect(page.getByTestId('server-status')).toContainText('server: ok');
});

test('an unknown address shows a page that leads back home', async ({ page }) => {
  // Loaded directly, as a shared link would be: the server answers index.html for app routes.
  await page.goto('/no-such-page');
  await expect(page.getByRole('heading', { name: 'Nothing here' })).toBeVisible();
  await page.getByRole('link', { name: 'Go to the start page.' }).click();
  await expect(page).toHaveURL('/');
  await expect(page.getByTestId('server-status')).toContainText('server: ok');
});

test('on first start the home page offers the demo, and only then', async ({ page, request }) => {
  // a new browser makes its own workspace: it has no session yet
  const info = await (await request.get(`${await newWorkspace(request)}/demo`)).json();
  await page.goto('/');
  await expect(page.getByTestId('server-status')).toContainText('server: ok');
  const offer = page.getByTestId('demo-offer');
  if (info.available && info.first_start) {
    await expect(offer).toContainText('Open the demo session');
    await offer.getByRole('link', { name: 'Open the demo session' }).click();
    await expect(page).toHaveURL(/\/demo$/);
  } else {
    await expect(offer).toHaveCount(0);
  }
});
