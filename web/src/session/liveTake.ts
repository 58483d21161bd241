/**
 * A live take for the session page: the line-in through the capture path, range-calibrated per
 * sensor serial on the way and solved frame by frame (mocap/liveSolver.ts), so the rig follows
 * the actor; the take is uploaded as it is recorded and stop() answers its recording id.
 */
import { sensorRange } from '../api/client';
import { sessionUploadsEndpoint } from '../capture/liveUpload';
import { NOMINAL_CYCLE_HZ } from '../dsp/signal';
import { LiveSolver } from '../mocap/liveSolver';
import { POSITIONS, solveBones, type SessionDoc } from './document';
import { liveFeed, type FrameFeed } from './frameFeed';

export interface LiveTake {
  feed: FrameFeed;
  /** (x, y, z, w) per bone, the latest frame's */
  quat: Float32Array;
}

/** `board`: the session's board (its serials, else the session's own; the take is given it).
 *  `editToken`: the session's edit link: the take uploads through it, into the session's
 *  workspace (not this browser's own), so every holder of the session's links can play it. */
export async function startLiveTake(
  doc: SessionDoc,
  board: {
    id: string;
    sensors: Partial<Record<(typeof POSITIONS)[number], string | null>>;
  } | null = null,
  editToken: string | null = null,
): Promise<LiveTake> {
  const serials = board?.sensors ?? doc.sensor_serials;
  const ranges = await Promise.all(
    POSITIONS.map((p) => (serials[p] ? sensorRange(serials[p]) : null)),
  );
  // the filters are set up before the lock has measured the rate: the nominal one (a 10 %
  // offset moves a 6 Hz cut-off by 0.6 Hz)
  const solver = new LiveSolver(solveBones(doc), NOMINAL_CYCLE_HZ);
  const feed = await liveFeed(
    `live ${doc.name || 'take'}`,
    ranges,
    (_t, v) => solver.push(v),
    board?.id ?? null,
    editToken ? sessionUploadsEndpoint(editToken) : undefined,
  );
  return { feed, quat: solver.quat };
}
