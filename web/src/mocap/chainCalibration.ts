/**
 * The mounting calibration of one chain from its two held poses (DESIGN.md section 2, item 2):
 * several sensors at once. Each pose holds the chain's sensors interleaved (frame by frame, 3
 * values per sensor, as StillDetector gives them); each bone gets its calibration and the
 * chain's problems are listed for a person, so a bad pose is asked for again.
 */
import {
  POSE_H_GRAVITY_LIMB,
  POSE_V_GRAVITY_LIMB,
  mountingCalibration,
  type MountingCalibration,
  type Vec3,
} from './mounting';

export interface ChainBone {
  name: string;
  expectA?: Vec3; // gravity in the limb frame in pose H (default (0, 0, −1))
  expectB?: Vec3; // in pose V (default (1, 0, 0); a torso: (−1, 0, 0))
}

export interface ChainCalibration {
  calibrations: Record<string, MountingCalibration>;
  problems: string[]; // empty: keep it
}

/** Sensor k's frames out of interleaved samples of S sensors. */
function sensorFrames(samples: Float64Array, S: number, k: number): Float64Array {
  const n = samples.length / (3 * S);
  const xyz = new Float64Array(3 * n);
  for (let i = 0; i < n; i++)
    xyz.set(samples.subarray(3 * (i * S + k), 3 * (i * S + k) + 3), 3 * i);
  return xyz;
}

/** bones[k] carries the chain's k-th sensor; poseH and poseV its interleaved frames (g). */
export function calibrateChain(
  bones: readonly ChainBone[],
  poseH: Float64Array,
  poseV: Float64Array,
): ChainCalibration {
  const S = bones.length;
  const calibrations: Record<string, MountingCalibration> = {};
  const problems: string[] = [];
  bones.forEach((bone, k) => {
    const label = bone.name.replaceAll('_', ' ');
    try {
      const c = mountingCalibration(
        sensorFrames(poseH, S, k),
        sensorFrames(poseV, S, k),
        bone.expectA ?? POSE_H_GRAVITY_LIMB,
        bone.expectB ?? POSE_V_GRAVITY_LIMB,
      );
      calibrations[bone.name] = c;
      problems.push(...c.problems.map((p) => `${label}: ${p}`));
    } catch (e) {
      problems.push(`${label}: ${e instanceof Error ? e.message : String(e)}`);
    }
  });
  return { calibrations, problems };
}
