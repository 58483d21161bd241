/**
 * Numbers with the precision they have (issue 12, item 5): a fixed number of decimals shows
 * 0.00043 g as "0.000 g", which reads as zero; two significant digits keep what is known.
 */

/** x with `digits` significant digits, without exponent notation or trailing zeros. */
export function significant(x: number, digits = 2): string {
  if (!Number.isFinite(x)) return String(x);
  if (x === 0) return '0';
  const decimals = Math.max(0, digits - 1 - Math.floor(Math.log10(Math.abs(x))));
  return String(Number(x.toFixed(Math.min(decimals, 20))));
}

/** "root 0.93 m · lowest joint on the ground": what ground contact did, where the user looks. */
export function heightsText(h: { rootM: number; lowestM: number }, grounded: boolean): string {
  const root = `root ${h.rootM.toFixed(2)} m`;
  if (grounded && Math.abs(h.lowestM) < 0.005) return `${root} · lowest joint on the ground`;
  return `${root} · lowest joint ${Math.abs(h.lowestM).toFixed(2)} m ${h.lowestM < 0 ? 'below' : 'above'} the ground`;
}

/** A time on a take's clock as m:ss.ss (seconds per minute, not a frame rate). */
export function formatTime(s: number): string {
  const m = Math.floor(s / 60);
  return `${m}:${(s - 60 * m).toFixed(2).padStart(5, '0')}`;
}
