/**
 * The mounting calibration of one chain, pose by pose (DESIGN.md section 2, item 2): the state
 * machine of the calibration wizard, without the page. Pose V (the rest pose: the limb hangs)
 * is taken first, by itself, once the chain's sensors are still for a second; then pose H, which
 * must differ from it. After pose H every bone of the chain is calibrated at once; a pose that was
 * not good enough is asked for again from pose V, with the reasons for a person.
 */
import { calibrateChain, type ChainBone } from './chainCalibration';
import type { MountingCalibration } from './mounting';
import { StillDetector, type StillPose, type StillState } from './stillness';

export type WizardStage = 'v' | 'h' | 'done';

export class MountingWizard {
  stage: WizardStage = 'v';
  message = '';
  /** The latest attempt's calibrations (shown with their quality even when asked again). */
  results: Record<string, MountingCalibration> = {};
  private readonly detector: StillDetector;
  private poseV: StillPose | null = null;

  /**
   * bones[k] carries sensors[k] (0..4); frameHz: the frames' rate (a pose is one second still).
   */
  constructor(
    private readonly bones: readonly ChainBone[],
    sensors: readonly number[],
    frameHz: number,
  ) {
    this.detector = new StillDetector(sensors, Math.max(10, Math.round(frameHz)));
  }

  /** 0..1: how far through the still second the current pose is. */
  get progress(): number {
    return this.detector.progress;
  }

  /** Why the progress is where it is (stillness.ts: StillState). */
  get stillState(): StillState {
    return this.detector.state;
  }

  /** One frame (15 values, g). Answers true when the stage or message changed. */
  push(valuesG: ArrayLike<number>): boolean {
    if (this.stage === 'done') return false;
    const pose = this.detector.push(valuesG);
    if (!pose) return false;
    if (this.stage === 'v') {
      this.detector.setPrevious(pose.means);
      this.poseV = pose;
      this.stage = 'h';
      this.message = 'Pose 1 taken.';
      return true;
    }
    const { calibrations, problems } = calibrateChain(
      this.bones,
      pose.samples,
      (this.poseV as StillPose).samples,
    );
    this.results = calibrations;
    if (problems.length) {
      this.detector.setPrevious(null);
      this.poseV = null;
      this.stage = 'v';
      this.message = `Once more, please: ${problems.join('; ')}`;
      return true;
    }
    this.stage = 'done';
    this.message = 'Calibrated and saved.';
    return true;
  }
}

/** What to ask the actor for, per chain, by its first bone (pose V first: the rest pose). */
export function posePrompts(firstBone: string): { v: string; h: string } {
  if (/torso|pelvis|spine/.test(firstBone))
    return { v: 'Stand upright and still', h: 'Lie on your back, face up' };
  if (/thigh|leg|shin/.test(firstBone))
    return { v: 'Stand straight, legs hanging', h: 'Lie on your back, leg straight' };
  return { v: 'Let the arm hang straight down', h: 'Raise it forward to horizontal, palm down' };
}
