/**
 * A live take for the session page: the line-in through the capture path, range-calibrated per
 * sensor serial on the way and solved frame by frame (mocap/liveSolver.ts), so the rig follows
 * the actor; the take is uploaded as it is recorded and stop() answers its recording id.
 */
import { sensorRange } from '../api/client';
import { NOMINAL_CYCLE_HZ } from '../dsp/signal';
import { LiveSolver } from '../mocap/liveSolver';
import { POSITIONS, solveBones, type SessionDoc } from './document';
import { liveFeed, type FrameFeed } from './frameFeed';

export interface LiveTake {
  feed: FrameFeed;
  /** (x, y, z, w) per bone, the latest frame's */
  quat: Float32Array;
}

/** `board`: the session's board (its serials, else the session's own; the take is given it). */
export async function startLiveTake(
  doc: SessionDoc,
  board: {
    id: string;
    sensors: Partial<Record<(typeof POSITIONS)[number], string | null>>;
  } | null = null,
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
  );
  return { feed, quat: solver.quat };
}
