/**
 * One look across the app: the few styled controls every page uses (kit.css). Touch first: every
 * control is at least 44 px tall (--kit-target), readable in light and dark (app.css's colour
 * variables), reachable by keyboard with a visible focus ring, and named for screen readers
 * (the browser tests find controls by role and name).
 */
import {
  useId,
  type ButtonHTMLAttributes,
  type InputHTMLAttributes,
  type KeyboardEvent,
  type ReactNode,
  type SelectHTMLAttributes,
} from 'react';
import './kit.css';

function cx(...names: (string | false | null | undefined)[]): string {
  return names.filter(Boolean).join(' ');
}

export type ButtonVariant = 'primary' | 'secondary' | 'quiet' | 'danger';

export interface ButtonProps extends ButtonHTMLAttributes<HTMLButtonElement> {
  variant?: ButtonVariant;
  size?: 'md' | 'lg';
  /** A toggle: shown pressed and announced as such (aria-pressed). */
  pressed?: boolean;
}

export function Button({
  variant = 'secondary',
  size = 'md',
  pressed,
  className,
  type = 'button',
  ...rest
}: ButtonProps) {
  return (
    <button
      type={type}
      aria-pressed={pressed}
      className={cx(
        'kit-button',
        `kit-button--${variant}`,
        size === 'lg' && 'kit-button--lg',
        className,
      )}
      {...rest}
    />
  );
}

interface FieldProps {
  label: ReactNode;
  /** Hide the label visually (still the control's accessible name). */
  hideLabel?: boolean;
  hint?: ReactNode;
}

export function Input({
  label,
  hideLabel,
  hint,
  className,
  id,
  ...rest
}: FieldProps & InputHTMLAttributes<HTMLInputElement>) {
  const auto = useId();
  const inputId = id ?? auto;
  const hintId = hint ? `${inputId}-hint` : undefined;
  return (
    <div className={cx('kit-field', className)}>
      <label
        htmlFor={inputId}
        className={cx('kit-field__label', hideLabel && 'kit-visually-hidden')}
      >
        {label}
      </label>
      <input id={inputId} className="kit-input" aria-describedby={hintId} {...rest} />
      {hint && (
        <span id={hintId} className="kit-field__hint">
          {hint}
        </span>
      )}
    </div>
  );
}

export interface SelectOption {
  value: string;
  label: string;
}

export function Select({
  label,
  hideLabel,
  hint,
  options,
  className,
  id,
  ...rest
}: FieldProps & SelectHTMLAttributes<HTMLSelectElement> & { options: readonly SelectOption[] }) {
  const auto = useId();
  const selectId = id ?? auto;
  return (
    <div className={cx('kit-field', className)}>
      <label
        htmlFor={selectId}
        className={cx('kit-field__label', hideLabel && 'kit-visually-hidden')}
      >
        {label}
      </label>
      <select id={selectId} className="kit-input kit-select" {...rest}>
        {options.map((o) => (
          <option key={o.value} value={o.value}>
            {o.label}
          </option>
        ))}
      </select>
      {hint && <span className="kit-field__hint">{hint}</span>}
    </div>
  );
}

/** Where arrow keys move the choice in a segmented control of n options (wrapping). */
export function nextIndex(key: string, current: number, n: number): number | null {
  if (n <= 0) return null;
  if (key === 'ArrowRight' || key === 'ArrowDown') return (current + 1) % n;
  if (key === 'ArrowLeft' || key === 'ArrowUp') return (current - 1 + n) % n;
  if (key === 'Home') return 0;
  if (key === 'End') return n - 1;
  return null;
}

export interface SegmentedControlProps<T extends string | number> {
  /** The group's accessible name (e.g. "Speed"). */
  label: string;
  options: readonly { value: T; label: string; title?: string }[];
  value: T;
  onChange: (value: T) => void;
  className?: string;
}

/** One choice of a few, as a row of radio buttons (arrow keys move the choice). */
export function SegmentedControl<T extends string | number>({
  label,
  options,
  value,
  onChange,
  className,
}: SegmentedControlProps<T>) {
  const current = options.findIndex((o) => o.value === value); // −1: none chosen
  const onKeyDown = (e: KeyboardEvent<HTMLDivElement>) => {
    const i = nextIndex(e.key, Math.max(current, 0), options.length);
    if (i === null) return;
    e.preventDefault();
    const next = options[i];
    if (!next) return;
    onChange(next.value);
    const buttons = e.currentTarget.querySelectorAll<HTMLButtonElement>('[role="radio"]');
    buttons[i]?.focus();
  };
  return (
    <div
      role="radiogroup"
      aria-label={label}
      className={cx('kit-segmented', className)}
      onKeyDown={onKeyDown}
    >
      {options.map((o, i) => (
        <button
          key={String(o.value)}
          type="button"
          role="radio"
          aria-checked={i === current}
          tabIndex={i === Math.max(current, 0) ? 0 : -1}
          title={o.title}
          className="kit-segmented__option"
          onClick={() => onChange(o.value)}
        >
          {o.label}
        </button>
      ))}
    </div>
  );
}

export function Panel({
  title,
  children,
  className,
  actions,
}: {
  title: ReactNode;
  children: ReactNode;
  className?: string;
  actions?: ReactNode;
}) {
  const id = useId();
  return (
    <section className={cx('kit-panel', className)} aria-labelledby={id}>
      <div className="kit-panel__head">
        <h3 id={id} className="kit-panel__title">
          {title}
        </h3>
        {actions}
      </div>
      {children}
    </section>
  );
}

export type Tone = 'info' | 'ok' | 'problem' | 'busy';

/** One line of state (saving, loading, an error a person can act on), announced politely. */
export function StatusLine({
  tone = 'info',
  children,
  className,
  ...rest
}: {
  tone?: Tone;
  children: ReactNode;
  className?: string;
} & Record<`data-${string}`, string>) {
  return (
    <p
      role={tone === 'problem' ? 'alert' : 'status'}
      className={cx('kit-status', `kit-status--${tone}`, className)}
      {...rest}
    >
      <span className="kit-status__dot" aria-hidden="true" />
      {children}
    </p>
  );
}

/** A checkbox with its label beside it; the whole row is the 44 px target. */
export function Checkbox({
  label,
  className,
  title,
  ...rest
}: { label: ReactNode } & Omit<InputHTMLAttributes<HTMLInputElement>, 'type'>) {
  return (
    <label className={cx('kit-check', className)} title={title}>
      <input type="checkbox" className="kit-check__box" {...rest} />
      <span>{label}</span>
    </label>
  );
}

/**
 * A file chooser drawn as a button (the browser's own is unstyled and small): the input stays in
 * the tab order and keeps its accessible name (`aria-label`, else the visible label). An
 * `aria-label` starts with the visible label (WCAG 2.5.3, label in name: a voice user says
 * what they see), and only adds to it.
 */
export function FileInput({
  label,
  variant = 'secondary',
  disabled,
  className,
  ...rest
}: {
  label: ReactNode;
  /** The page's main action (primary) or one among others (secondary, the default). */
  variant?: 'primary' | 'secondary';
} & Omit<InputHTMLAttributes<HTMLInputElement>, 'type'>) {
  return (
    <label
      className={cx('kit-button', `kit-button--${variant}`, 'kit-file', className)}
      aria-disabled={disabled || undefined}
    >
      <input type="file" className="kit-visually-hidden" disabled={disabled} {...rest} />
      {label}
    </label>
  );
}
