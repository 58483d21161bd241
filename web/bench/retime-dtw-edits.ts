/**
 * Rapid edits on the peak timeline with dtw (issue 14): the time from the last of N edits to its
 * dtw map, through the page's own DtwRunner (ui/retimeDtwJob.ts) and its worker script
 * (ui/retimeDtw.worker.ts, built by Vite) in a real worker thread (Node's worker_threads behind
 * the Web Worker calls the runner makes; `terminate` ends a running job as a browser's does).
 * Two bursts: "dtw chosen, then pins moved" (the first edit a job without pins, the longest;
 * then N − 1 edits each moving one pin by a frame, EDIT_GAP_MS apart) and "pins moved" (all N
 * move the pin). The runner before (a running job always runs to its end: `restart: false`)
 * against the one now (once the edits pause, a stale job with longer to run than a fresh
 * worker's extra cost is ended, and the newest job sent with the take and the clip to a fresh
 * worker). Also one edit with the worker idle (the common case: the one worker kept), and what
 * a fresh worker's first job costs over a kept worker's.
 *
 *   cd web && npx vite-node bench/retime-dtw-edits.ts [--trials 5] [--edits 5]
 *   (or npm run bench:retime-dtw-edits; in `make bench` as "retiming on the page, rapid edits")
 */
import { mkdtempSync, rmSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { fileURLToPath } from 'node:url';
import { Worker as ThreadWorker } from 'node:worker_threads';
import { build } from 'vite';
import { DtwRunner, SETTLE_MS } from '../src/ui/retimeDtwJob';
import { armCase, type Case } from './retime-dtw-cases';

const arg = (name: string, dflt: number) => {
  const i = process.argv.indexOf(name);
  return i > 0 ? Number(process.argv[i + 1]) : dflt;
};
const TRIALS = arg('--trials', 5);
const EDITS = arg('--edits', 5);
const EDIT_GAP_MS = 100; // between the edits (a key held on a marker repeats faster)

/** The worker script as the page gets it (Vite's build), and a bootstrap giving it `self`. */
async function builtWorker(dir: string): Promise<string> {
  const entry = fileURLToPath(new URL('../src/ui/retimeDtw.worker.ts', import.meta.url));
  await build({
    configFile: fileURLToPath(new URL('../vite.config.ts', import.meta.url)), // its aliases
    logLevel: 'silent',
    worker: { format: 'es' }, // retimeDtwJob.ts names the worker (pageDtwRunner)
    build: {
      outDir: dir,
      emptyOutDir: false,
      minify: false,
      lib: { entry, formats: ['es'], fileName: () => 'worker.mjs' },
    },
  });
  const boot = join(dir, 'boot.mjs');
  writeFileSync(
    boot,
    `import { parentPort } from 'node:worker_threads';
globalThis.self = {
  set onmessage(f) { parentPort.on('message', (data) => f({ data })); },
  postMessage: (m) => parentPort.postMessage(m),
};
await import('./worker.mjs');
`,
  );
  return boot;
}

/** A worker thread behind the calls DtwRunner makes of a Web Worker. */
class ThreadAsWorker {
  onmessage: ((event: { data: unknown }) => void) | null = null;
  onerror: ((event: { message: string; preventDefault?: () => void }) => void) | null = null;
  private readonly w: ThreadWorker;
  constructor(path: string) {
    this.w = new ThreadWorker(path);
    this.w.on('message', (data) => this.onmessage?.({ data }));
    this.w.on('error', (e: Error) => this.onerror?.({ message: e.message }));
  }
  postMessage(message: unknown, transfer: ArrayBuffer[]): void {
    this.w.postMessage(message, transfer);
  }
  terminate(): void {
    void this.w.terminate();
  }
}

const sleep = (ms: number) => new Promise((r) => setTimeout(r, ms));

function stats(ms: number[]): { med: number; p95: number; max: number } {
  const s = [...ms].sort((a, b) => a - b);
  return {
    med: s[s.length >> 1] as number,
    p95: s[Math.min(s.length - 1, Math.ceil(0.95 * s.length) - 1)] as number,
    max: s[s.length - 1] as number,
  };
}

/** The pin the edits move (the middle of the span; the e-th edit moves it e clip frames). */
function pinOf(c: Case, e: number) {
  const { startS, endS, durationS } = c.inputs.span;
  return {
    take_t: startS + 0.5 * (endS - startS),
    source_t: 0.5 * durationS + e / 30,
    pinned: true,
  };
}

/** ms from the last of EDITS edits (EDIT_GAP_MS apart) to its knots; the runner's counts. */
async function rapidEdits(
  runner: DtwRunner,
  c: Case,
  firstWithoutPins: boolean,
): Promise<{ ms: number; spawned: number; restarted: number }> {
  const before = { ...runner.counts };
  let last: Promise<unknown> = Promise.resolve();
  let t0 = 0;
  for (let e = 0; e < EDITS; e++) {
    if (e) await sleep(EDIT_GAP_MS);
    t0 = performance.now();
    last = runner.run(c.inputs, c.frames, e === 0 && firstWithoutPins ? [] : [pinOf(c, e)]);
    last.catch(() => undefined); // superseded ones reject
  }
  await last;
  const ms = performance.now() - t0;
  await sleep(50);
  return {
    ms,
    spawned: runner.counts.spawned - before.spawned,
    restarted: runner.counts.restarted - before.restarted,
  };
}

async function main(): Promise<void> {
  const dir = mkdtempSync(join(tmpdir(), 'dtw-edits-'));
  try {
    const boot = await builtWorker(dir);
    const spawn = () => new ThreadAsWorker(boot) as unknown as Worker;
    console.log(
      `${EDITS} edits ${EDIT_GAP_MS} ms apart; ms from the last edit to its dtw knots, ` +
        `median / p95 / max over ${TRIALS} trials (judged after a ${SETTLE_MS} ms pause)`,
    );
    console.log('');
    console.log(
      '| case | burst | one job, worker kept | last edit, before (a stale job runs to its end) | ' +
        'last edit, now | workers ended per burst, now |',
    );
    console.log('|---|---|---|---|---|---|');
    const fmt = (x: { med: number; p95: number; max: number }) =>
      `${x.med.toFixed(0)} / ${x.p95.toFixed(0)} / ${x.max.toFixed(0)}`;
    const extra: string[] = [];
    for (const c of [armCase(6, 1), armCase(30, 3)]) {
      const pin = [pinOf(c, EDITS - 1)]; // the last edit's job
      // the common case: one edit, the worker idle and holding the take (kept)
      const kept = new DtwRunner(spawn);
      await kept.run(c.inputs, c.frames, pin); // spawned, sent
      const idle: number[] = [];
      for (let r = 0; r < TRIALS; r++) {
        const t0 = performance.now();
        await kept.run(c.inputs, c.frames, pin);
        idle.push(performance.now() - t0);
      }
      kept.dispose();
      // a fresh worker's first job (cold code, the take and clip sent) over a kept one's
      const fresh: number[] = [];
      for (let r = 0; r < TRIALS; r++) {
        const one = new DtwRunner(spawn);
        const t0 = performance.now();
        await one.run(c.inputs, c.frames, pin);
        fresh.push(performance.now() - t0);
        one.dispose();
      }
      extra.push(
        `${c.name}: a fresh worker's first job ${stats(fresh).med.toFixed(0)} ms, ` +
          `a kept worker's ${stats(idle).med.toFixed(0)} ms`,
      );
      for (const firstWithoutPins of [true, false]) {
        const row = [
          c.name,
          firstWithoutPins ? 'dtw chosen, then pins moved' : 'pins moved',
          fmt(stats(idle)),
        ];
        const ended: number[] = [];
        for (const restart of [false, true]) {
          const runner = new DtwRunner(spawn, { restart });
          await runner.run(c.inputs, c.frames, []); // timed: a fresh worker's first job
          await runner.run(c.inputs, c.frames, pin); // and a kept one's
          const ms: number[] = [];
          for (let r = 0; r < TRIALS; r++) {
            const got = await rapidEdits(runner, c, firstWithoutPins);
            ms.push(got.ms);
            if (restart) ended.push(got.restarted);
          }
          runner.dispose();
          row.push(fmt(stats(ms)));
        }
        row.push(`${Math.min(...ended)}–${Math.max(...ended)}`);
        console.log(`| ${row.join(' | ')} |`);
      }
    }
    console.log('');
    for (const line of extra) console.log(`- ${line}`);
  } finally {
    rmSync(dir, { recursive: true, force: true });
  }
}

await main();
