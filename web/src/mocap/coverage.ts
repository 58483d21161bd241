/**
 * Coverage of a range-calibration sweep (DESIGN.md section 2, item 1): the directions a sensor
 * has been held in, counted on evenly spread directions (a Fibonacci sphere, like the server's
 * accmocap.mocap.range_cal.coverage), so the coverage sphere fills in as the user turns it.
 */

export class Coverage {
  readonly directions: Float64Array; // 3 per direction, unit
  readonly hit: Uint8Array;
  private readonly cosMin: number;

  constructor(
    readonly count = 32,
    angleDeg = 35,
  ) {
    this.directions = new Float64Array(3 * count);
    this.hit = new Uint8Array(count);
    this.cosMin = Math.cos((angleDeg * Math.PI) / 180);
    for (let i = 0; i < count; i++) {
      const z = 1 - (2 * (i + 0.5)) / count;
      const r = Math.sqrt(1 - z * z);
      const phi = Math.PI * (1 + Math.sqrt(5)) * (i + 0.5);
      this.directions[3 * i] = r * Math.cos(phi);
      this.directions[3 * i + 1] = r * Math.sin(phi);
      this.directions[3 * i + 2] = z;
    }
  }

  /** A still reading (any unit): marks the directions within the angle. */
  add(x: number, y: number, z: number): void {
    const n = Math.sqrt(x * x + y * y + z * z);
    if (!(n > 0)) return;
    for (let i = 0; i < this.count; i++) {
      const c =
        ((this.directions[3 * i] as number) * x +
          (this.directions[3 * i + 1] as number) * y +
          (this.directions[3 * i + 2] as number) * z) /
        n;
      if (c >= this.cosMin) this.hit[i] = 1;
    }
  }

  /** Fraction of directions reached (the server refuses a sweep below 0.6). */
  get fraction(): number {
    let k = 0;
    for (let i = 0; i < this.count; i++) k += this.hit[i] as number;
    return k / this.count;
  }

  reset(): void {
    this.hit.fill(0);
  }
}
