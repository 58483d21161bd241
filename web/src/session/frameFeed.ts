/**
 * Frames for the calibration wizard, one at a time as they would arrive live: either a decoded
 * recording played back in real time (an uploaded sweep or calibration take, or the demo's), or
 * the line-in through the capture path (web/src/capture), range-calibrated per position on the
 * way. The consumer gets DATA_SLOTS values in g per frame in a buffer it must not keep.
 * `frameHz` is the frames' measured rate (a recording's times; live, the capture's lock).
 */
import { CaptureSession } from '../capture/captureSession';
import { FRAME_STRIDE, FRAME_T, FRAME_VALUES } from '../dsp/demux';
import { DATA_SLOTS, NOMINAL_CYCLE_HZ } from '../dsp/signal';
import { applySensorRange, type SensorRangeJson } from '../mocap/rangeCal';
import { frameRateHz } from '../mocap/smoothing';
import { loadFrames } from '../api/client';

export type FrameConsumer = (tS: number, valuesG: Float64Array) => void;

export interface FrameFeed {
  readonly frameHz: number;
  /** 0..1 through a recording; NaN live */
  readonly progress: number;
  stop(): Promise<string | null>;
}

const _values = new Float64Array(DATA_SLOTS);

/** Plays a decoded recording's calibrated frames in real time (× speed) into the consumer. */
export async function recordingFeed(
  recordingId: string,
  consumer: FrameConsumer,
  speed = 1,
  onEnd?: () => void,
): Promise<FrameFeed> {
  const frames = await loadFrames(recordingId, true);
  const frameHz = frames.n > 1 ? frameRateHz(frames.t) : NOMINAL_CYCLE_HZ;
  let i = 0;
  let stopped = false;
  const t0 = performance.now();
  const start = frames.n ? (frames.t[0] as number) : 0;
  const step = () => {
    if (stopped) return;
    const target = start + ((performance.now() - t0) / 1000) * speed;
    while (i < frames.n && (frames.t[i] as number) <= target) {
      for (let c = 0; c < DATA_SLOTS; c++)
        _values[c] = (frames.columns[c] as Float32Array)[i] as number;
      consumer(frames.t[i] as number, _values);
      i++;
    }
    if (i >= frames.n) {
      stopped = true;
      onEnd?.();
      return;
    }
    requestAnimationFrame(step);
  };
  requestAnimationFrame(step);
  return {
    frameHz,
    get progress() {
      return frames.n ? i / frames.n : 1;
    },
    stop: async () => {
      stopped = true;
      return null;
    },
  };
}

/**
 * The line-in, through CaptureSession (which also uploads the take: stop() answers what it
 * answers, the new recording's reference). ranges[k]: position k's range calibration, or null
 * to pass full-scale values through.
 */
export async function liveFeed(
  name: string,
  ranges: (SensorRangeJson | null)[],
  consumer: FrameConsumer,
  board: string | null = null, // the board recorded with (its id): the take knows its serials
  uploadEndpoint?: string, // the tus endpoint (default the workspace's)
): Promise<FrameFeed> {
  const session = await CaptureSession.start(
    { name, board, ...(uploadEndpoint ? { uploadEndpoint } : {}) },
    {
      onFrames: (frames, count) => {
        for (let f = 0; f < count; f++) {
          const o = f * FRAME_STRIDE;
          for (let c = 0; c < DATA_SLOTS; c++) _values[c] = frames[o + FRAME_VALUES + c] as number;
          ranges.forEach((r, k) => {
            if (r) applySensorRange(r, _values, 3 * k, 3, 1);
          });
          consumer(frames[o + FRAME_T] as number, _values);
        }
      },
    },
  );
  return {
    get frameHz() {
      return session.measuredCycleHz ?? NOMINAL_CYCLE_HZ; // frames come once it is locked
    },
    progress: NaN,
    stop: () => session.stop(),
  };
}
