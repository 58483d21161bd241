/**
 * Automatic pairing of the animation's peaks with the take's (DESIGN.md section 5, retiming).
 * The animation's peaks are placed on the take's clock by the current warp (`animT`); an
 * order-preserving alignment (dynamic programming) then picks the pairs with the largest total
 * score, so pairs never cross. A pair scores (1 − |Δt| / tolerance) · (½ + ½ · min(ra, rb) /
 * max(ra, rb)), ra and rb being each peak's prominence over its own track's largest, and is
 * allowed only while |Δt| < tolerance. `mergePins` lets the user's pins override proposals.
 *
 * Python twin: server/accmocap/mocap/pairs.py (shared/vectors/mocap.propose_pairs).
 */

function relative(p: ArrayLike<number>): Float64Array {
  let top = 0;
  for (let i = 0; i < p.length; i++) top = Math.max(top, p[i] as number);
  const out = new Float64Array(p.length);
  for (let i = 0; i < p.length; i++) out[i] = top > 0 ? (p[i] as number) / top : 1;
  return out;
}

/** Pairs [take peak index, animation peak index], both increasing; times must be increasing. */
export function proposePairs(
  takeT: ArrayLike<number>,
  takeProminence: ArrayLike<number>,
  animT: ArrayLike<number>,
  animProminence: ArrayLike<number>,
  toleranceS: number,
): Array<[number, number]> {
  const n = takeT.length;
  const m = animT.length;
  if (n === 0 || m === 0) return [];
  const ra = relative(takeProminence);
  const rb = relative(animProminence);
  const w = (i: number, j: number): number => {
    const dt = Math.abs((takeT[i] as number) - (animT[j] as number));
    if (!(dt < toleranceS)) return -Infinity;
    const a = ra[i] as number;
    const b = rb[j] as number;
    return (1 - dt / toleranceS) * (0.5 + (0.5 * Math.min(a, b)) / Math.max(a, b));
  };
  const W = m + 1;
  const S = new Float64Array((n + 1) * W); // S[i, j]: best score of take peaks < i, anim < j
  for (let i = 1; i <= n; i++) {
    let run = S[i * W] as number;
    for (let j = 1; j <= m; j++) {
      const wij = w(i - 1, j - 1);
      const match = wij === -Infinity ? -Infinity : (S[(i - 1) * W + j - 1] as number) + wij;
      run = Math.max(run, Math.max(S[(i - 1) * W + j] as number, match));
      S[i * W + j] = run;
    }
  }
  const pairs: Array<[number, number]> = [];
  let i = n;
  let j = m;
  while (i > 0 && j > 0) {
    const wij = w(i - 1, j - 1);
    if (wij !== -Infinity && S[i * W + j] === (S[(i - 1) * W + j - 1] as number) + wij) {
      pairs.push([i - 1, j - 1]);
      i--;
      j--;
    } else if (S[i * W + j] === S[(i - 1) * W + j]) {
      i--;
    } else {
      j--;
    }
  }
  return pairs.reverse();
}

export interface TimedPair {
  take_t: number; // s, take clock
  source_t: number; // s, animation clock
  pinned: boolean;
}

/** Every pin, and the proposals that neither cross a pin nor come within minGapS of one. */
export function mergePins(
  proposed: ReadonlyArray<readonly [number, number]>,
  pins: ReadonlyArray<readonly [number, number]>,
  minGapS: number,
): TimedPair[] {
  const sortedPins = [...pins].sort((a, b) => a[0] - b[0] || a[1] - b[1]);
  const out: TimedPair[] = sortedPins.map(([t, s]) => ({ take_t: t, source_t: s, pinned: true }));
  for (const [t, s] of proposed) {
    const clash = sortedPins.some(
      ([pt, ps]) =>
        Math.abs(t - pt) < minGapS || Math.abs(s - ps) < minGapS || (t - pt) * (s - ps) <= 0,
    );
    if (!clash) out.push({ take_t: t, source_t: s, pinned: false });
  }
  return out.sort((a, b) => a.take_t - b.take_t);
}
