/**
 * Applying a range calibration (DESIGN.md section 2, item 1): a_g = M · (v − o) per sensor, with
 * the JSON form `accmocap calibrate-range` writes (server/accmocap/mocap/range_cal.py,
 * RangeCalibration.to_dict). Only `apply` lives here: fitting is the server's job.
 */
import { DATA_SLOTS } from '../dsp/signal';

export interface SensorRangeJson {
  offset_fs: number[]; // 3, full-scale units
  matrix_g_per_fs: number[][]; // 3x3, g per full-scale unit
}

export interface RangeCalibrationJson {
  method?: string;
  sensors: SensorRangeJson[];
}

/** One sensor's (v − o) then M·, on xyz triples in place (x0, y0, z0, x1, ...). */
export function applySensorRange(
  cal: SensorRangeJson,
  xyz: Float64Array,
  offset = 0,
  stride = 3,
  n = xyz.length / 3,
): Float64Array {
  const o = cal.offset_fs;
  const M = cal.matrix_g_per_fs;
  const o0 = o[0] as number;
  const o1 = o[1] as number;
  const o2 = o[2] as number;
  const r0 = M[0] as number[];
  const r1 = M[1] as number[];
  const r2 = M[2] as number[];
  for (let i = 0, j = offset; i < n; i++, j += stride) {
    const x = (xyz[j] as number) - o0;
    const y = (xyz[j + 1] as number) - o1;
    const z = (xyz[j + 2] as number) - o2;
    xyz[j] = (r0[0] as number) * x + (r0[1] as number) * y + (r0[2] as number) * z;
    xyz[j + 1] = (r1[0] as number) * x + (r1[1] as number) * y + (r1[2] as number) * z;
    xyz[j + 2] = (r2[0] as number) * x + (r2[1] as number) * y + (r2[2] as number) * z;
  }
  return xyz;
}

/** (n, columns) full-scale frame values, row-major, to g in place, one sensor per 3 columns. */
export function applyRangeCalibration(
  cal: RangeCalibrationJson,
  values: Float64Array,
  columns = DATA_SLOTS,
): Float64Array {
  const n = values.length / columns;
  cal.sensors.forEach((s, k) => applySensorRange(s, values, 3 * k, columns, n));
  return values;
}
