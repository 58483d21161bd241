/**
 * The cubic spline through samples at a uniform rate, with scipy's default end condition
 * (`scipy.interpolate.CubicSpline(x, y, bc_type='not-a-knot')`): what accmocap.retime
 * interpolates a clip's key points with (retime/animation.py), so the page's resynthesis
 * between keys is the command line's.
 *
 * Uniform spacing h makes not-a-knot simple: with M the second derivatives, the interior
 * equations are M[i-1] + 4 M[i] + M[i+1] = 6 (y[i+1] − 2 y[i] + y[i-1]) / h², and the two
 * not-a-knot conditions (M[0] = 2 M[1] − M[2], the same at the end) turn the first and last of
 * them into 6 M[1] = r[1] and 6 M[n-2] = r[n-2]; the rest is tridiagonal (Thomas algorithm).
 * Python twin: scipy itself (shared/vectors/mocap.cubic_spline).
 */

/** Spline of `columns` interleaved channels: y[f * columns + c] is channel c at x = f / rateHz. */
export class UniformCubicSpline {
  private readonly y: Float64Array;
  private readonly m: Float64Array; // second derivatives, same layout as y
  private readonly n: number;
  private readonly h: number;

  constructor(
    y: ArrayLike<number>,
    private readonly columns: number,
    rateHz: number,
  ) {
    this.y = Float64Array.from(y);
    this.n = Math.floor(this.y.length / columns);
    this.h = 1 / rateHz;
    this.m = new Float64Array(this.y.length);
    const n = this.n;
    if (n < 3) return; // two samples: a line (M = 0)
    const h2 = this.h * this.h;
    const rhs = (c: number, i: number): number =>
      (6 *
        ((this.y[(i + 1) * columns + c] as number) -
          2 * (this.y[i * columns + c] as number) +
          (this.y[(i - 1) * columns + c] as number))) /
      h2;
    const cp = new Float64Array(n);
    const dp = new Float64Array(n);
    for (let c = 0; c < columns; c++) {
      const M = (i: number, v: number): void => {
        this.m[i * columns + c] = v;
      };
      if (n === 3) {
        const v = rhs(c, 1) / 6; // a parabola
        M(0, v);
        M(1, v);
        M(2, v);
        continue;
      }
      const first = rhs(c, 1) / 6;
      const last = rhs(c, n - 2) / 6;
      M(1, first);
      M(n - 2, last);
      // interior i = 2 .. n-3: M[i-1] + 4 M[i] + M[i+1] = r[i], M[1] and M[n-2] known
      const lo = 2;
      const hi = n - 3;
      for (let i = lo; i <= hi; i++) {
        let d = rhs(c, i);
        if (i === lo) d -= first;
        if (i === hi) d -= last;
        const b = 4 - (i > lo ? (cp[i - 1] as number) : 0);
        cp[i] = 1 / b;
        dp[i] = (d - (i > lo ? (dp[i - 1] as number) : 0)) / b;
      }
      for (let i = hi; i >= lo; i--) {
        const v =
          (dp[i] as number) -
          (i < hi ? (cp[i] as number) * (this.m[(i + 1) * columns + c] as number) : 0);
        M(i, v);
      }
      M(0, 2 * (this.m[columns + c] as number) - (this.m[2 * columns + c] as number));
      M(
        n - 1,
        2 * (this.m[(n - 2) * columns + c] as number) - (this.m[(n - 3) * columns + c] as number),
      );
    }
  }

  /** All channels at x (s), clamped to the samples' span, into out (columns values). */
  at(x: number, out: Float64Array, offset = 0): void {
    const { n, h, columns } = this;
    if (n === 1) {
      for (let c = 0; c < columns; c++) out[offset + c] = this.y[c] as number;
      return;
    }
    const u = Math.min(Math.max(x / h, 0), n - 1);
    const i = Math.min(Math.floor(u), n - 2);
    const t = u - i;
    const s = 1 - t;
    const a = ((s * s * s - s) * h * h) / 6;
    const b = ((t * t * t - t) * h * h) / 6;
    for (let c = 0; c < columns; c++) {
      const k0 = i * columns + c;
      const k1 = k0 + columns;
      out[offset + c] =
        s * (this.y[k0] as number) +
        t * (this.y[k1] as number) +
        a * (this.m[k0] as number) +
        b * (this.m[k1] as number);
    }
  }
}
