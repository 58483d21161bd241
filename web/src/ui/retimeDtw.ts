/**
 * The peak timeline's `dtw` method: the clip's specific force resynthesised on the take's clock
 * under the warp through the pairs, aligned to the take's measured curve by constrained DTW
 * (mocap/dtw.ts `dtwWarpFromCurves`, the twin of server/accmocap/mocap/dtw.py), the pins as hard
 * anchors. Until that twin is on main this offers nothing (DTW_AVAILABLE false): the page then
 * lists linear and smooth only.
 */
import type { TimedPair } from '../mocap/pairs';
import type { Span } from '../session/retiming';
import type { Frames } from '../session/framesBinary';

export const DTW_AVAILABLE = false;

export interface DtwInputs {
  span: Span;
  points: Float64Array; // the clip's sensor points, 3 per point per clip frame
  K: number; // points per frame
  clip: { fps: number };
  take: { curve: Float64Array };
}

/** Dense knots of the dtw warp, or null when DTW is not available. */
export function dtwKnotsFor(
  _inputs: DtwInputs,
  _frames: Frames,
  _pairs: readonly TimedPair[],
): { takeT: number[]; sourceT: number[] } | null {
  return null;
}
