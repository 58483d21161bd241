/**
 * src/api/schema.d.ts is generated from shared/openapi.json (the server's committed spec) by
 * `npm run api:generate`. This regenerates it and fails when the committed file is stale.
 */
import { execFileSync } from 'node:child_process';
import { mkdtempSync, readFileSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { fileURLToPath } from 'node:url';
import { format, resolveConfig } from 'prettier';
import { describe, expect, it } from 'vitest';

const webRoot = fileURLToPath(new URL('../..', import.meta.url));
const committed = join(webRoot, 'src/api/schema.d.ts');

describe('the typed API (src/api/schema.d.ts)', () => {
  it('matches shared/openapi.json: run `npm run api:generate` in web/ when this fails', async () => {
    const dir = mkdtempSync(join(tmpdir(), 'accmocap-schema-'));
    try {
      const out = join(dir, 'schema.d.ts');
      execFileSync(
        join(webRoot, 'node_modules/.bin/openapi-typescript'),
        [join(webRoot, '../shared/openapi.json'), '-o', out],
        { stdio: 'pipe' },
      );
      const config = (await resolveConfig(committed)) ?? {};
      const fresh = await format(readFileSync(out, 'utf8'), { ...config, filepath: committed });
      expect(readFileSync(committed, 'utf8')).toBe(fresh);
    } finally {
      rmSync(dir, { recursive: true, force: true });
    }
  }, 30_000);
});
