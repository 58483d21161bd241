/**
 * Opening a session for playback: read it, wait until the take it plays is decoded, load its
 * frames (in g) and solve them (zero-phase smoothing at the document's cut-off, DESIGN.md
 * section 2 item 5). The session page shows the progress sentences it reports. A view link's
 * take loads progressively (progressiveFrames.ts): the review page shows the first seconds while
 * the rest comes.
 */
import {
  ApiError,
  loadFrames,
  loadSession,
  recordingStatus,
  sessionRecordings,
  waitDecoded,
  type LoadedSession,
} from '../api/client';
import { DATA_SLOTS, NOMINAL_CYCLE_HZ } from '../dsp/signal';
import { DEFAULT_CUTOFF_HZ, frameRateHz } from '../mocap/smoothing';
import { solveFrames, type Solved } from '../mocap/solve';
import { prewarmRenderWorker } from '../scene/renderWorkerPool';
import type { RigSpec } from '../scene/Rig';
import { playedTake, rigSpec, solveBones } from './document';
import type { Frames } from './framesBinary';
import { loadProgressive, type ProgressiveTake } from './progressiveFrames';
import { takeReport, type TakeReport } from './takeReport';

export interface OpenedTake {
  session: LoadedSession;
  takeId: string | null; // the recording played
  frames: Frames;
  solved: Solved;
  spec: RigSpec;
  report: TakeReport; // upside-down calibrations, unreliable limbs
  /** Why the take's frames cannot be shown in g (no serials, no range calibration), or null. */
  blocked: string | null;
  /** A view link's take, still loading (frames and solved are its arrays), or null. */
  progressive: ProgressiveTake | null;
}

const NO_FRAMES: Frames = {
  n: 0,
  t: new Float64Array(0),
  columns: Array.from({ length: DATA_SLOTS }, () => new Float32Array(0)),
  flags: new Uint8Array(0),
  calibrated: true,
};

/** The session at `token`, playing `takeId` (default: the document's own choice). */
export async function openTake(
  token: string,
  takeId: string | null,
  onStatus: (sentence: string) => void,
  signal?: AbortSignal,
): Promise<OpenedTake> {
  const session = await loadSession(token);
  const doc = session.document;
  const take = takeId ?? playedTake(doc);
  let frames = NO_FRAMES;
  let blocked: string | null = null;
  if (take) {
    try {
      await waitDecoded(
        take,
        (r) =>
          onStatus(
            r.note // e.g. its board's profile changed
              ? `The recording “${r.name}” is ${r.note}: ${Math.round(100 * r.progress)} %`
              : `Decoding the recording “${r.name}”: ${Math.round(100 * r.progress)} %`,
          ),
        signal,
      );
    } catch (e) {
      // a take the decoder refused: the session still opens (its other takes, the wizard),
      // saying why this one cannot play, instead of an error in place of the page
      if (!(e instanceof ApiError && e.status === 422) || session.access !== 'edit') throw e;
      blocked = `its recording could not be decoded: ${e.message}`;
    }
  }
  if (take && !blocked) {
    onStatus('Loading frames…');
    try {
      if (session.access === 'view') {
        prewarmRenderWorker(); // the review page draws in it: its script loads meanwhile
        const cutoff = doc.smoothing_hz ?? DEFAULT_CUTOFF_HZ;
        const progressive = await loadProgressive(take, {
          bones: solveBones(doc),
          cutoffHz: cutoff > 0 ? cutoff : null,
          signal,
        });
        const { frames: all, solved } = progressive;
        const report = takeReport(doc, all.columns, progressive.loaded);
        return {
          session,
          takeId: take,
          frames: all,
          solved,
          spec: rigSpec(doc),
          report,
          blocked: null,
          progressive,
        };
      }
      frames = await loadFrames(take, true);
    } catch (e) {
      // the take cannot be put in g yet: the page offers the fix instead of an error
      if (!(e instanceof ApiError && e.status === 409)) throw e;
      blocked = e.message;
    }
  }
  const frameHz = frames.n > 1 ? frameRateHz(frames.t) : NOMINAL_CYCLE_HZ; // measured
  const cutoff = doc.smoothing_hz ?? DEFAULT_CUTOFF_HZ;
  const solved = solveFrames(frames.columns, frames.n, solveBones(doc), {
    cutoffHz: cutoff > 0 && cutoff < frameHz / 2 ? cutoff : null,
    frameHz,
  });
  const report = takeReport(doc, frames.columns, frames.n);
  return {
    session,
    takeId: take,
    frames,
    solved,
    spec: rigSpec(doc),
    report,
    blocked,
    progressive: null,
  };
}

/** The session's takes with the recordings' names (the id where a name cannot be read): the
 * session's recordings in one request; one each only for a take the saved session does not
 * hold yet (added since its last save). */
export async function takeNames(ids: readonly string[]): Promise<Record<string, string>> {
  const listed = await sessionRecordings().catch(() => []);
  const names = new Map(listed.map((r) => [r.id, r.name || r.id]));
  const rest = await Promise.all(
    ids
      .filter((id) => !names.has(id))
      .map((id) =>
        recordingStatus(id).then(
          (r) => [id, r.name || id] as const,
          () => [id, id] as const,
        ),
      ),
  );
  for (const [id, name] of rest) names.set(id, name);
  return Object.fromEntries(ids.map((id) => [id, names.get(id) ?? id]));
}
