/** A labelled progress bar; `value` 0..1, or null while unknown. */
export function ProgressBar({
  label,
  value,
  tone = 'normal',
}: {
  label: string;
  value: number | null;
  tone?: 'normal' | 'ok' | 'problem';
}) {
  const pct = value === null ? null : Math.round(Math.max(0, Math.min(1, value)) * 100);
  return (
    <div className={`progress progress--${tone}`}>
      <div
        className="progress__track"
        role="progressbar"
        aria-label={label}
        aria-valuemin={0}
        aria-valuemax={100}
        aria-valuenow={pct ?? undefined}
      >
        <div className="progress__fill" style={{ width: `${pct ?? 0}%` }} />
      </div>
    </div>
  );
}
