/** One input channel's level: peak as a bar on a dBFS scale, clipping in the problem colour. */

const FLOOR_DB = -60; // dBFS at the left end of the bar
const CLIP_FS = 0.999; // a peak this close to full scale is clipping

export function toDbfs(levelFs: number): number {
  return levelFs > 0 ? 20 * Math.log10(levelFs) : -Infinity;
}

export function LevelMeter({
  label,
  peakFs,
  rmsFs,
}: {
  label: string;
  peakFs: number;
  rmsFs: number;
}) {
  const peakDb = toDbfs(peakFs);
  const fraction = Math.max(0, Math.min(1, (peakDb - FLOOR_DB) / -FLOOR_DB));
  const rmsFraction = Math.max(0, Math.min(1, (toDbfs(rmsFs) - FLOOR_DB) / -FLOOR_DB));
  const clipping = peakFs >= CLIP_FS;
  const text = Number.isFinite(peakDb) ? `${peakDb.toFixed(1)} dBFS` : 'silent';
  return (
    <div className={`meter${clipping ? ' meter--clip' : ''}`}>
      <span className="meter__label">{label}</span>
      <div
        className="meter__track"
        role="meter"
        aria-label={`${label} peak level`}
        aria-valuemin={FLOOR_DB}
        aria-valuemax={0}
        aria-valuenow={Number.isFinite(peakDb) ? Math.round(peakDb) : FLOOR_DB}
        aria-valuetext={clipping ? `${text}, clipping` : text}
      >
        <div className="meter__rms" style={{ width: `${rmsFraction * 100}%` }} />
        <div className="meter__peak" style={{ width: `${fraction * 100}%` }} />
      </div>
      <span className="meter__value">{clipping ? 'CLIP' : text}</span>
    </div>
  );
}
