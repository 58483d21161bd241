/**
 * A session's takes (issue 12, item 2): any number, each with a role (range sweep, mounting
 * calibration, motion), in the order the actor recorded them. Pure edits of the document; the
 * recording's name is the recording's own (renamed through the API, shown everywhere).
 */
import type { SessionDoc, TakeRole } from './document';

export const TAKE_ROLES: readonly { role: TakeRole; label: string }[] = [
  { role: 'range_sweep', label: 'range sweep' },
  { role: 'mounting_calibration', label: 'mounting calibration' },
  { role: 'motion', label: 'motion' },
];

/** The take moved by `by` places (−1: up), clamped to the list. */
export function movedTake(doc: SessionDoc, recordingId: string, by: number): SessionDoc {
  const i = doc.takes.findIndex((t) => t.recording_id === recordingId);
  if (i < 0) return doc;
  const j = Math.min(doc.takes.length - 1, Math.max(0, i + by));
  if (i === j) return doc;
  const takes = [...doc.takes];
  const [take] = takes.splice(i, 1);
  if (take) takes.splice(j, 0, take);
  return { ...doc, takes };
}

export function withTakeRole(doc: SessionDoc, recordingId: string, role: TakeRole): SessionDoc {
  return {
    ...doc,
    takes: doc.takes.map((t) => (t.recording_id === recordingId ? { ...t, role } : t)),
  };
}

/** Without the take; the played take falls back to the document's own choice. */
export function withoutTake(doc: SessionDoc, recordingId: string): SessionDoc {
  return {
    ...doc,
    takes: doc.takes.filter((t) => t.recording_id !== recordingId),
    active_take: doc.active_take === recordingId ? null : doc.active_take,
  };
}
