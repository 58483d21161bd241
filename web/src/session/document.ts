/**
 * The session document as the web edits it (the server keeps unknown keys:
 * accmocap.api.models.SessionDocument). Rig templates, sensor assignment, mounting calibrations
 * per bone, twist keys per joint.
 */
import type { MountingCalibration } from '../mocap/mounting';
import type { TwistKey } from '../mocap/twist';

export type Position = 's1' | 's2' | 's3' | 's4' | 's5';
export const POSITIONS: readonly Position[] = ['s1', 's2', 's3', 's4', 's5'];

export interface RigBone {
  name: string;
  parent: string | null;
  length_m: number;
  offset_m: [number, number, number]; // in the parent's limb frame (global for a root)
  /** gravity in the limb frame in the calibration's two poses (default: H, V) */
  expect_a?: [number, number, number];
  expect_b?: [number, number, number];
}

export interface Rig {
  template: string;
  root_m: [number, number, number];
  bones: RigBone[];
}

export interface BoneTwistKey extends TwistKey {
  bone: string;
}

export type StoredMounting = Partial<MountingCalibration> & {
  R_limb_from_sensor: number[] | number[][];
};

export interface SessionDoc {
  name: string;
  demo?: boolean;
  rig: Rig | null;
  sensor_assignment: Record<string, { position: Position }>;
  mounting_calibrations: Record<string, StoredMounting>;
  twist_keys: BoneTwistKey[];
  peak_markers: unknown[];
  recordings: string[];
  take_recording_id?: string;
  calibration_recording_id?: string;
  [key: string]: unknown;
}

const UP: [number, number, number] = [-1, 0, 0]; // a bone pointing up: gravity along −x

/** Skeleton templates (issue 6): upper body, one arm, legs. Lengths in metres. */
export const TEMPLATES: Readonly<Record<string, { label: string; rig: Rig }>> = {
  upper_body: {
    label: 'Upper body: torso and both arms',
    rig: {
      template: 'upper_body',
      root_m: [0, 0, 1],
      bones: [
        { name: 'torso', parent: null, length_m: 0.5, offset_m: [0, 0, 0], expect_b: UP },
        { name: 'right_upper_arm', parent: 'torso', length_m: 0.3, offset_m: [0, -0.18, 0] },
        { name: 'right_forearm', parent: 'right_upper_arm', length_m: 0.27, offset_m: [0, 0, 0] },
        { name: 'left_upper_arm', parent: 'torso', length_m: 0.3, offset_m: [0, 0.18, 0] },
        { name: 'left_forearm', parent: 'left_upper_arm', length_m: 0.27, offset_m: [0, 0, 0] },
      ],
    },
  },
  one_arm: {
    label: 'One arm: upper arm, forearm, hand',
    rig: {
      template: 'one_arm',
      root_m: [0, -0.18, 1.5],
      bones: [
        { name: 'upper_arm', parent: null, length_m: 0.3, offset_m: [0, 0, 0] },
        { name: 'forearm', parent: 'upper_arm', length_m: 0.27, offset_m: [0, 0, 0] },
        { name: 'hand', parent: 'forearm', length_m: 0.09, offset_m: [0, 0, 0] },
      ],
    },
  },
  legs: {
    label: 'Legs: pelvis, thighs and shins',
    rig: {
      template: 'legs',
      root_m: [0, 0, 1],
      bones: [
        { name: 'pelvis', parent: null, length_m: 0.1, offset_m: [0, 0, 0], expect_b: UP },
        { name: 'right_thigh', parent: 'pelvis', length_m: 0.45, offset_m: [-0.1, -0.1, 0] },
        { name: 'right_shin', parent: 'right_thigh', length_m: 0.43, offset_m: [0, 0, 0] },
        { name: 'left_thigh', parent: 'pelvis', length_m: 0.45, offset_m: [-0.1, 0.1, 0] },
        { name: 'left_shin', parent: 'left_thigh', length_m: 0.43, offset_m: [0, 0, 0] },
      ],
    },
  },
};

export function emptyDocument(name = ''): SessionDoc {
  return {
    name,
    rig: structuredClone((TEMPLATES.upper_body as { rig: Rig }).rig),
    sensor_assignment: {},
    mounting_calibrations: {},
    twist_keys: [],
    peak_markers: [],
    recordings: [],
  };
}

/** R_limb_from_sensor of a stored calibration as 9 numbers (row-major); identity if absent. */
export function mountingMatrix(m: StoredMounting | undefined): number[] {
  if (!m) return [1, 0, 0, 0, 1, 0, 0, 0, 1];
  const R = m.R_limb_from_sensor;
  return Array.isArray(R[0]) ? (R as number[][]).flat() : (R as number[]);
}

/** The keys of one joint, sorted by time. */
export function keysOf(doc: SessionDoc, bone: string): TwistKey[] {
  return doc.twist_keys
    .filter((k) => k.bone === bone)
    .map(({ t_s, twist_rad }) => ({ t_s, twist_rad }))
    .sort((a, b) => a.t_s - b.t_s);
}
