import { expect, test } from '@playwright/test';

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
  await page.goto('/');
  // Client-side navigation, as a link inside the app would do it.
  await page.evaluate(() => {
    history.pushState({}, '', '/no-such-page');
    dispatchEvent(new PopStateEvent('popstate'));
  });
  await expect(page.getByRole('heading', { name: 'Nothing here' })).toBeVisible();
  await page.getByRole('link', { name: 'Go to the start page.' }).click();
  await expect(page).toHaveURL('/');
  await expect(page.getByTestId('server-status')).toContainText('server: ok');
});
