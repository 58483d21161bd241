/**
 * The wizard's templates and the simulator's are one (issue 12, item 4): the simulator performs
 * the poses the wizard asks for each bone, so both must hold the same rigs.
 * shared/templates.json is written from accmocap.sim.templates.
 */
import { readFileSync } from 'node:fs';
import { fileURLToPath } from 'node:url';
import { describe, expect, it } from 'vitest';
import { TEMPLATES } from './document';

const SHARED = fileURLToPath(new URL('../../../shared/templates.json', import.meta.url));
const simulator = JSON.parse(readFileSync(SHARED, 'utf8')) as Record<string, { rig: unknown }>;

describe('skeleton templates', () => {
  it('are the simulator’s, bone for bone (lengths, offsets, expected gravity per pose)', () => {
    expect(Object.keys(TEMPLATES).sort()).toEqual(Object.keys(simulator).sort());
    for (const [name, t] of Object.entries(TEMPLATES)) {
      expect(t.rig, name).toEqual(simulator[name]?.rig);
    }
  });
});
