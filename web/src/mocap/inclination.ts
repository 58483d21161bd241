/**
 * Inclination of a limb: the angle, in degrees, between its gravity reading a_limb and
 * ĝ = (0, 0, −1) (DESIGN.md section 2, item 3). The paper's eq. (2), atan2(√(ax²+ay²), az), is
 * the angle from +z; in its own sign convention (a static sensor reads the direction of gravity)
 * the angle to ĝ is atan2(√(ax²+ay²), −az): 0° when a_limb = ĝ, 180° when a_limb = −ĝ, 90° when
 * horizontal. The length of a does not matter. A zero vector has no direction: NaN.
 *
 * Python twin: server/accmocap/mocap/inclination.py; both are held to shared/vectors/mocap.inclination_deg.
 */

const DEG_PER_RAD = 180 / Math.PI;

/** Inclination in degrees of one reading a = (ax, ay, az), any unit (g, full scale). */
export function inclinationDeg(ax: number, ay: number, az: number): number {
  if (ax === 0 && ay === 0 && az === 0) return NaN;
  return Math.atan2(Math.hypot(ax, ay), -az) * DEG_PER_RAD;
}

/**
 * Batch form: xyz holds triples (x0, y0, z0, x1, ...); writes one inclination per triple into
 * out_deg and returns it. Allocates nothing.
 *
 * @throws RangeError if xyz is not whole triples or out_deg is shorter than the triple count
 */
export function inclinationDegBatch<T extends Float32Array | Float64Array>(
  xyz: Float32Array | Float64Array,
  outDeg: T,
): T {
  const n = xyz.length / 3;
  if (!Number.isInteger(n)) {
    throw new RangeError(`inclinationDegBatch: ${xyz.length} values are not whole xyz triples`);
  }
  if (outDeg.length < n) {
    throw new RangeError(`inclinationDegBatch: output holds ${outDeg.length}, needs ${n}`);
  }
  for (let i = 0, j = 0; i < n; i++, j += 3) {
    // Indices are in range by the checks above; `as number` only satisfies noUncheckedIndexedAccess.
    outDeg[i] = inclinationDeg(xyz[j] as number, xyz[j + 1] as number, xyz[j + 2] as number);
  }
  return outDeg;
}
