/**
 * Twist keys (t_s, twist_rad) per joint, interpolated (DESIGN.md section 2, item 3): unwrapped
 * key to key (each step the short way: 179° then −179° turns 2°, not 358°), Catmull-Rom cubic
 * between keys (non-uniform tangents), held before the first and after the last key, wrapped to
 * [−π, π).
 *
 * Python twin: server/accmocap/mocap/twist.py (shared/vectors/mocap.twist_at).
 */

const TWO_PI = 2 * Math.PI;

export interface TwistKey {
  t_s: number;
  twist_rad: number;
}

export function wrapRad(x: number): number {
  return x - TWO_PI * Math.floor((x + Math.PI) / TWO_PI);
}

/**
 * Keys prepared for fast evaluation: times and unwrapped values and tangents. Build once per
 * edit, evaluate per frame with `at` (no allocation).
 */
export class TwistTrack {
  readonly t: Float64Array;
  readonly v: Float64Array;
  readonly m: Float64Array;

  constructor(keys: readonly TwistKey[]) {
    const sorted = [...keys].sort((p, q) => p.t_s - q.t_s);
    const n = sorted.length;
    this.t = new Float64Array(n);
    this.v = new Float64Array(n);
    this.m = new Float64Array(n);
    for (let i = 0; i < n; i++) {
      const k = sorted[i] as TwistKey;
      this.t[i] = k.t_s;
      this.v[i] =
        i === 0
          ? k.twist_rad
          : (this.v[i - 1] as number) + wrapRad(k.twist_rad - (this.v[i - 1] as number));
    }
    if (n >= 2) {
      const t = this.t;
      const v = this.v;
      this.m[0] = ((v[1] as number) - (v[0] as number)) / ((t[1] as number) - (t[0] as number));
      this.m[n - 1] =
        ((v[n - 1] as number) - (v[n - 2] as number)) /
        ((t[n - 1] as number) - (t[n - 2] as number));
      for (let i = 1; i < n - 1; i++) {
        this.m[i] =
          ((v[i + 1] as number) - (v[i - 1] as number)) /
          ((t[i + 1] as number) - (t[i - 1] as number));
      }
    }
  }

  /** Twist in radians at t_s. */
  at(tS: number): number {
    const n = this.t.length;
    if (n === 0) return 0;
    if (n === 1) return wrapRad(this.v[0] as number);
    const t = this.t;
    // binary search: the last key with t <= tS, clamped to 0 .. n − 2
    let lo = 0;
    let hi = n - 1;
    while (hi - lo > 1) {
      const mid = (lo + hi) >> 1;
      if ((t[mid] as number) <= tS) lo = mid;
      else hi = mid;
    }
    const i = lo;
    const t0 = t[i] as number;
    const h = (t[i + 1] as number) - t0;
    let s = (tS - t0) / h;
    if (s < 0) s = 0;
    else if (s > 1) s = 1;
    const s2 = s * s;
    const s3 = s2 * s;
    const value =
      (2 * s3 - 3 * s2 + 1) * (this.v[i] as number) +
      (s3 - 2 * s2 + s) * h * (this.m[i] as number) +
      (-2 * s3 + 3 * s2) * (this.v[i + 1] as number) +
      (s3 - s2) * h * (this.m[i + 1] as number);
    return wrapRad(value);
  }
}

/** Adds or replaces (within half a frame, `toleranceS`) the key at t_s; returns a new array. */
export function setKey(keys: readonly TwistKey[], key: TwistKey, toleranceS = 1 / 120): TwistKey[] {
  const out = keys.filter((k) => Math.abs(k.t_s - key.t_s) > toleranceS);
  out.push(key);
  out.sort((p, q) => p.t_s - q.t_s);
  return out;
}
