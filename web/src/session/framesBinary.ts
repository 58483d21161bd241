/**
 * The binary frames form (shared/frames-binary.md, `application/vnd.accmocap.frames` v1): views
 * into the body, no copies. Python reference: accmocap.api.frames_binary.
 */

export interface Frames {
  n: number;
  t: Float64Array; // s
  /** 15 columns s1x .. s5z (g when calibrated, else full scale) */
  columns: Float32Array[];
  flags: Uint8Array;
  calibrated: boolean;
}

export function parseFrames(buf: ArrayBuffer): Frames {
  const dv = new DataView(buf);
  const magic = String.fromCharCode(...new Uint8Array(buf, 0, 4));
  if (magic !== 'AMFR' || dv.getUint16(4, true) !== 1) {
    throw new Error('the server sent something that is not accmocap frames (version 1)');
  }
  const columns = dv.getUint16(6, true);
  const n = dv.getUint32(8, true);
  const h = dv.getUint32(12, true);
  const calibrated = (dv.getUint32(16, true) & 1) === 1;
  const t = new Float64Array(buf, h, n);
  const cols = Array.from(
    { length: columns },
    (_, c) => new Float32Array(buf, h + 8 * n + 4 * n * c, n),
  );
  const pad = (8 - ((4 * n * columns) % 8)) % 8;
  const flags = new Uint8Array(buf, h + 8 * n + 4 * n * columns + pad, n);
  return { n, t, columns: cols, flags, calibrated };
}
