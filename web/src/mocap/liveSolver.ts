/**
 * The live solver: one frame at a time as the line-in delivers it, the bones' orientations as
 * quaternions for the rig. Causal smoothing (no look-ahead, DESIGN.md section 2, item 5) per
 * channel, then solve.ts's per-frame step per bone, so live and playback solve alike.
 * Allocates in the constructor only.
 */
import { DATA_SLOTS } from '../dsp/signal';
import { LowpassLive, DEFAULT_CUTOFF_HZ } from './smoothing';
import { boneQuaternion, type SolveBone } from './solve';

const CHANNELS = DATA_SLOTS; // 5 sensors × 3 axes (shared/signal.json)

export class LiveSolver {
  /** (x, y, z, w) per bone, the latest frame's; at rest (identity) until a frame arrives. */
  readonly quat: Float32Array;
  private readonly filters: LowpassLive[];
  private readonly smoothed = new Float64Array(CHANNELS);

  constructor(
    private readonly bones: readonly SolveBone[],
    frameHz: number, // Hz, the frames' rate
    cutoffHz: number = DEFAULT_CUTOFF_HZ, // Hz
  ) {
    this.quat = new Float32Array(4 * bones.length);
    for (let b = 0; b < bones.length; b++) this.quat[4 * b + 3] = 1;
    this.filters = Array.from({ length: CHANNELS }, () => new LowpassLive(cutoffHz, frameHz));
  }

  /** One frame: 15 values in g (sensor s, axis k at 3·s + k). */
  push(valuesG: ArrayLike<number>): void {
    const v = this.smoothed;
    for (let c = 0; c < CHANNELS; c++) {
      v[c] = (this.filters[c] as LowpassLive).push(valuesG[c] as number);
    }
    for (let b = 0; b < this.bones.length; b++) {
      const bone = this.bones[b] as SolveBone;
      if (bone.sensor < 0) continue;
      const o = 3 * bone.sensor;
      boneQuaternion(
        bone.R_limb_from_sensor,
        v[o] as number,
        v[o + 1] as number,
        v[o + 2] as number,
        this.quat,
        4 * b,
      );
    }
  }
}
