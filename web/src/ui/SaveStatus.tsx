/** The autosave's state in words, the same on every page that edits a session. */
import type { SaveState } from '../session/Autosaver';

const TEXT: Record<SaveState, (message: string) => string> = {
  saved: () => 'All changes saved',
  pending: () => 'Unsaved changes…',
  saving: () => 'Saving…',
  conflict: (m) => `Not saved: ${m}`,
  error: (m) => `Not saved yet (will retry): ${m}`,
};

export function SaveStatus({ state, message }: { state: SaveState; message: string }) {
  return (
    <span
      className={`session__save${state === 'conflict' ? ' session__save--conflict' : ''}`}
      data-save-state={state}
      role="status"
    >
      {TEXT[state](message)}
    </span>
  );
}
