/**
 * The peak timeline's dtw job timed in Node (V8), as the page's worker runs it
 * (ui/retimeDtw.ts dtwKnotsFor): a swinging arm keyed in slow motion (30 fps) and the take of it
 * at real speed with a drifting pace (60 Hz, readings synthesised from the same arm), for a short
 * take (6 s, one sensor, the vitest's), a longer one (30 s, three sensors) and that one with the
 * pose held 2 s before and after the motion (dtw then polishes several distinct starts; without
 * the stillness they are one once clipped to the take). Median and p95 of the job's wall time
 * over runs, after a warm-up. In `make bench` ("retiming on the page").
 *
 *   cd web && npx vite-node bench/retime-dtw.ts [--runs 7]    (or npm run bench:retime-dtw)
 */
import { armCase } from './retime-dtw-cases';
import { dtwKnotsFor } from '../src/ui/retimeDtw';

const at = process.argv.indexOf('--runs');
const RUNS = at > 0 ? Number(process.argv[at + 1]) : 7;

console.log('| case | job median ms | job p95 ms | runs |');
console.log('|---|---|---|---|');
for (const c of [armCase(6, 1), armCase(30, 3), armCase(30, 3, 2)]) {
  dtwKnotsFor(c.inputs, c.frames, []); // warm-up
  const ms: number[] = [];
  for (let r = 0; r < RUNS; r++) {
    const t0 = performance.now();
    dtwKnotsFor(c.inputs, c.frames, []);
    ms.push(performance.now() - t0);
  }
  ms.sort((a, b) => a - b);
  const med = ms[ms.length >> 1] as number;
  const p95 = ms[Math.min(ms.length - 1, Math.ceil(0.95 * ms.length) - 1)] as number;
  console.log(`| ${c.name} | ${med.toFixed(1)} | ${p95.toFixed(1)} | ${RUNS} |`);
}
