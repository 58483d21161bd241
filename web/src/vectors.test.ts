/**
 * Runs every cross-language test vector in shared/vectors against the TypeScript implementation
 * registered for its kind in src/vectorKinds.ts (format: shared/vectors/README.md). The Python
 * twin is tests/python/test_vectors.py; both are held to the same expected values.
 */
import { readdirSync, readFileSync } from 'node:fs';
import { join, relative, sep } from 'node:path';
import { fileURLToPath } from 'node:url';
import { describe, expect, it } from 'vitest';
import { VECTOR_KINDS, type VectorContext } from './vectorKinds';

const VECTORS_DIR = fileURLToPath(new URL('../../shared/vectors/', import.meta.url));
const SCHEMA_FILE = 'vector.schema.json';

interface Tolerance {
  abs: number;
  rel?: number;
}

interface Vector {
  kind: string;
  name: string;
  description: string;
  input: Record<string, unknown>;
  expected: Record<string, unknown>;
  tolerance: Tolerance;
}

function isRecord(value: unknown): value is Record<string, unknown> {
  return typeof value === 'object' && value !== null && !Array.isArray(value);
}

/** The structural part of vector.schema.json (the full check is on the Python side). */
function parseVector(text: string, file: string): Vector {
  const v: unknown = JSON.parse(text);
  const ok =
    isRecord(v) &&
    typeof v.kind === 'string' &&
    typeof v.name === 'string' &&
    typeof v.description === 'string' &&
    isRecord(v.input) &&
    isRecord(v.expected) &&
    isRecord(v.tolerance) &&
    typeof v.tolerance.abs === 'number' &&
    (v.tolerance.rel === undefined || typeof v.tolerance.rel === 'number');
  if (!ok) throw new Error(`${file}: not a vector (see shared/vectors/vector.schema.json)`);
  return v as unknown as Vector;
}

function isNumericLike(value: unknown): value is ArrayLike<number> {
  return (
    ArrayBuffer.isView(value) &&
    !(value instanceof DataView) &&
    !(value instanceof BigInt64Array) &&
    !(value instanceof BigUint64Array)
  );
}

/**
 * Throws an Error naming the first place where `actual` differs from `expected`:
 * objects key by key (keys of `expected` only), lists element by element, numbers within
 * |a - e| <= abs + rel * |e|, null in `expected` stands for NaN (or is null), anything else
 * must be equal.
 */
export function assertMatches(
  actual: unknown,
  expected: unknown,
  tol: Tolerance,
  where = '',
): void {
  if (expected === null && actual === null) return; // a JSON null (a document's "none")
  if (expected === null || typeof expected === 'number') {
    if (typeof actual !== 'number')
      throw new Error(`${where}: got ${String(actual)}, expected a number`);
    if (expected === null) {
      if (!Number.isNaN(actual)) throw new Error(`${where}: got ${actual}, expected NaN (null)`);
      return;
    }
    const limit = tol.abs + (tol.rel ?? 0) * Math.abs(expected);
    if (!(Math.abs(actual - expected) <= limit)) {
      throw new Error(
        `${where}: got ${actual}, expected ${expected} (abs ${tol.abs}, rel ${tol.rel ?? 0})`,
      );
    }
  } else if (Array.isArray(expected)) {
    const list: ArrayLike<unknown> | undefined =
      Array.isArray(actual) || isNumericLike(actual) ? (actual as ArrayLike<unknown>) : undefined;
    if (!list) throw new Error(`${where}: got ${String(actual)}, expected a list`);
    if (list.length !== expected.length) {
      throw new Error(`${where}: ${list.length} values, expected ${expected.length}`);
    }
    expected.forEach((e: unknown, i) => assertMatches(list[i], e, tol, `${where}[${i}]`));
  } else if (isRecord(expected)) {
    if (!isRecord(actual)) throw new Error(`${where}: got ${String(actual)}, expected an object`);
    for (const [key, e] of Object.entries(expected)) {
      if (!(key in actual)) throw new Error(`${where}.${key}: missing from the output`);
      assertMatches(actual[key], e, tol, `${where}.${key}`);
    }
  } else if (actual !== expected) {
    throw new Error(`${where}: got ${String(actual)}, expected ${String(expected)}`);
  }
}

const vectorFiles = readdirSync(VECTORS_DIR, { recursive: true, encoding: 'utf8' })
  .filter((f) => f.endsWith('.json') && f !== SCHEMA_FILE)
  .map((f) => f.split(sep).join('/'))
  .sort();

const context: VectorContext = {
  readFile: (relativePath) => {
    const path = join(VECTORS_DIR, relativePath);
    if (relative(VECTORS_DIR, path).startsWith('..')) {
      throw new Error(`vector file ${relativePath} is outside shared/vectors`);
    }
    return new Uint8Array(readFileSync(path));
  },
};

describe('shared/vectors', () => {
  it('has vectors to run', () => {
    expect(vectorFiles.length).toBeGreaterThan(0);
  });

  for (const file of vectorFiles) {
    const vector = parseVector(readFileSync(join(VECTORS_DIR, file), 'utf8'), file);
    const adapter = VECTOR_KINDS[vector.kind];
    if (!adapter) {
      it.skip(`${file}: kind "${vector.kind}" has no TypeScript implementation`, () => {});
      continue;
    }
    it(`${file}: ${vector.description}`, () => {
      expect(file).toBe(`${vector.kind}/${vector.name}.json`);
      const actual = adapter(vector.input, context);
      assertMatches(actual, vector.expected, vector.tolerance, vector.name);
    });
  }
});

describe('assertMatches', () => {
  const tol = { abs: 1e-9 };

  it('accepts values within tolerance and NaN for null', () => {
    expect(() =>
      assertMatches({ x: new Float64Array([1, NaN]) }, { x: [1 + 1e-10, null] }, tol),
    ).not.toThrow();
  });

  it('names the first value beyond tolerance', () => {
    expect(() => assertMatches({ x: [1, 2] }, { x: [1, 2.1] }, tol, 'v')).toThrow(
      'v.x[1]: got 2, expected 2.1',
    );
  });

  it('applies the relative tolerance', () => {
    expect(() => assertMatches(1001, 1000, { abs: 0, rel: 1e-3 })).not.toThrow();
    expect(() => assertMatches(1002, 1000, { abs: 0, rel: 1e-3 })).toThrow('expected 1000');
  });

  it('fails on a number where NaN is expected, a missing key or a wrong length', () => {
    expect(() => assertMatches([0], [null], tol)).toThrow('expected NaN');
    expect(() => assertMatches({}, { x: 1 }, tol)).toThrow('.x: missing');
    expect(() => assertMatches([1], [1, 2], tol)).toThrow('1 values, expected 2');
    expect(() => assertMatches('a', 'b', tol)).toThrow('got a, expected b');
  });
});
