import { rmSync } from 'node:fs';

/** Removes the server's temporary data folder made by playwright.config.ts. */
export default function globalTeardown(): void {
  const dataDir = process.env.ACCMOCAP_E2E_DATA;
  if (dataDir?.includes('accmocap-e2e-')) rmSync(dataDir, { recursive: true, force: true });
}
