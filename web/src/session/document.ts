/**
 * The session document: its types are generated from the server's model
 * (accmocap.session.document -> shared/openapi.json -> src/api/schema.d.ts), never written here.
 * What the server answers (`-Output`: every field present) is what the web holds and edits; it
 * is also a valid body for a write. Below: the skeleton templates, an empty document, and the
 * pure reads and edits the pages share.
 */
import type { components } from '../api/schema';
import { groundContactOn } from '../mocap/ground';
import { fromRows, stillnessG, type MountingCalibration as Computed } from '../mocap/mounting';
import type { SolveBone } from '../mocap/solve';
import { setKey, wrapRad, type TwistKey as Key } from '../mocap/twist';
import type { RigSpec } from '../scene/Rig';

type Schemas = components['schemas'];
export type SessionDoc = Schemas['SessionDocument-Output'];
export type Rig = Schemas['Rig-Output'];
export type RigBone = Schemas['RigBone-Output'];
export type MountingCalibration = Schemas['MountingCalibration-Output'];
export type PoseStats = Schemas['PoseStats'];
export type TwistKey = Schemas['TwistKey'];
export type Take = Schemas['Take-Output'];
export type TakeRole = Take['role'];
export type SensorSerials = Schemas['SensorSerials-Output'];
export type Clip = Schemas['Clip-Output'];
export type TimeMap = Schemas['TimeMap-Output'];
export type Retiming = Schemas['Retiming-Output'];
export type Comment = Schemas['Comment-Output'];
export type Position = Schemas['SensorAssignment']['position'];

export const DOCUMENT_VERSION = 1; // accmocap.session.document.DOCUMENT_VERSION
export const POSITIONS: readonly Position[] = ['s1', 's2', 's3', 's4', 's5'];

// What src/mocap/mounting.ts computes is what the document stores: this fails to compile if the
// twins' shape and the server's model drift apart.
const _sameShape = (
  c: Computed,
): Omit<MountingCalibration, 'position' | 'pose_a_span_s' | 'pose_b_span_s'> => c;
void _sameShape;

const H: [number, number, number] = [0, 0, -1]; // pose H: limb z up (gravity along −z)
const V: [number, number, number] = [1, 0, 0]; // pose V: bone down
const UP: [number, number, number] = [-1, 0, 0]; // a bone pointing up in pose V (torso, pelvis)

function bone(
  name: string,
  parent: string | null,
  length_m: number,
  offset_m: [number, number, number] = [0, 0, 0],
  expect_b = V,
): RigBone {
  return { name, parent, length_m, offset_m, expect_a: H, expect_b };
}

/** Skeleton templates (issue 6): upper body, one arm, legs. Lengths in metres. */
export const TEMPLATES: Readonly<Record<string, { label: string; rig: Rig }>> = {
  upper_body: {
    label: 'Upper body: torso and both arms',
    rig: {
      template: 'upper_body',
      root_m: [0, 0, 1],
      bones: [
        bone('torso', null, 0.5, [0, 0, 0], UP),
        bone('right_upper_arm', 'torso', 0.3, [0, -0.18, 0]),
        bone('right_forearm', 'right_upper_arm', 0.27),
        bone('left_upper_arm', 'torso', 0.3, [0, 0.18, 0]),
        bone('left_forearm', 'left_upper_arm', 0.27),
      ],
    },
  },
  one_arm: {
    label: 'One arm: upper arm, forearm, hand',
    rig: {
      template: 'one_arm',
      root_m: [0, -0.18, 1.5],
      bones: [
        bone('upper_arm', null, 0.3),
        bone('forearm', 'upper_arm', 0.27),
        bone('hand', 'forearm', 0.09),
      ],
    },
  },
  legs: {
    label: 'Legs: pelvis, thighs and shins',
    rig: {
      template: 'legs',
      root_m: [0, 0, 1],
      bones: [
        bone('pelvis', null, 0.1, [0, 0, 0], UP),
        bone('right_thigh', 'pelvis', 0.45, [-0.1, -0.1, 0]),
        bone('right_shin', 'right_thigh', 0.43),
        bone('left_thigh', 'pelvis', 0.45, [-0.1, 0.1, 0]),
        bone('left_shin', 'left_thigh', 0.43),
      ],
    },
  },
};

export function templateRig(template: string): Rig {
  return structuredClone((TEMPLATES[template] ?? (TEMPLATES.upper_body as { rig: Rig })).rig);
}

export function emptyDocument(name = ''): SessionDoc {
  return {
    version: DOCUMENT_VERSION,
    name,
    demo: false,
    rig: templateRig('upper_body'),
    sensor_assignment: {},
    sensor_serials: { s1: null, s2: null, s3: null, s4: null, s5: null },
    board: null,
    mounting_calibrations: {},
    twist_keys: [],
    smoothing_hz: null,
    ground_contact: null,
    takes: [],
    active_take: null,
    clips: [],
    retiming: [],
    comments: [],
  };
}

// -- reads --------------------------------------------------------------------------------

/** The recording the session plays: the chosen take, else the last motion take, else any. */
export function playedTake(doc: SessionDoc): string | null {
  const motion = doc.takes.filter((t) => t.role === 'motion');
  return doc.active_take ?? motion.at(-1)?.recording_id ?? doc.takes.at(-1)?.recording_id ?? null;
}

/** The first take of a role (its recording id), or null. */
export function takeWithRole(doc: SessionDoc, role: TakeRole): string | null {
  return doc.takes.find((t) => t.role === role)?.recording_id ?? null;
}

/** The keys of one joint, sorted by time. */
export function keysOf(doc: SessionDoc, boneName: string): Key[] {
  return doc.twist_keys
    .filter((k) => k.bone === boneName)
    .map(({ t_s, twist_rad }) => ({ t_s, twist_rad }))
    .sort((a, b) => a.t_s - b.t_s);
}

/** The rig as the scene and the chain need it (parents as indices). */
export function rigSpec(doc: SessionDoc): RigSpec {
  const bones = doc.rig?.bones ?? [];
  const names = bones.map((b) => b.name);
  return {
    names,
    parents: bones.map((b) => (b.parent ? names.indexOf(b.parent) : -1)),
    lengthM: bones.map((b) => b.length_m),
    offsetM: bones.flatMap((b) => b.offset_m),
    rootM: doc.rig?.root_m ?? [0, 0, 1],
    ground: groundContactOn(doc.ground_contact, names),
  };
}

/** Per bone: its sensor (−1: none, or not mounting-calibrated) and R_limb_from_sensor. */
export function solveBones(doc: SessionDoc): SolveBone[] {
  return (doc.rig?.bones ?? []).map((b) => {
    const pos = doc.sensor_assignment[b.name]?.position;
    const sensor = pos ? POSITIONS.indexOf(pos) : -1;
    const cal = doc.mounting_calibrations[b.name];
    return {
      sensor: cal ? sensor : -1,
      R_limb_from_sensor: cal ? fromRows(cal.R_limb_from_sensor) : [1, 0, 0, 0, 1, 0, 0, 0, 1],
    };
  });
}

/** The mounting quality line the wizard shows for one bone. */
export function mountingQualityText(boneName: string, c: MountingCalibration | Computed): string {
  return (
    `${boneName.replaceAll('_', ' ')}: poses ${c.angle_ab_deg.toFixed(1)}° apart (off by ` +
    `${c.angle_error_deg.toFixed(1)}°), still to ${stillnessG(c).toFixed(3)} g`
  );
}

// -- edits (each answers a new document) --------------------------------------------------

/** Keys the twist of one joint at t_s (a key within a frame of another replaces it). */
export function withTwistKey(
  doc: SessionDoc,
  boneName: string,
  tS: number,
  twistRad: number,
): SessionDoc {
  const mine = setKey(keysOf(doc, boneName), { t_s: tS, twist_rad: wrapRad(twistRad) });
  const others = doc.twist_keys.filter((k) => k.bone !== boneName);
  return { ...doc, twist_keys: [...others, ...mine.map((k) => ({ bone: boneName, ...k }))] };
}

export function withoutTwistKeys(doc: SessionDoc, boneName: string): SessionDoc {
  return { ...doc, twist_keys: doc.twist_keys.filter((k) => k.bone !== boneName) };
}

/** A recording joins the session in a role (once). */
export function withTake(doc: SessionDoc, recordingId: string, role: TakeRole): SessionDoc {
  if (doc.takes.some((t) => t.recording_id === recordingId)) return doc;
  return { ...doc, takes: [...doc.takes, { recording_id: recordingId, role }] };
}

/** Stores computed calibrations for bones, with the sensor each was made with. */
export function withMountings(
  doc: SessionDoc,
  computed: Readonly<Record<string, Computed>>,
): SessionDoc {
  const cals = { ...doc.mounting_calibrations };
  for (const [name, c] of Object.entries(computed)) {
    cals[name] = {
      ...c,
      position: doc.sensor_assignment[name]?.position ?? null,
      pose_a_span_s: null,
      pose_b_span_s: null,
    };
  }
  return { ...doc, mounting_calibrations: cals };
}

/** Sets or clears (blank) a position's sensor serial. */
export function withSerial(doc: SessionDoc, position: Position, serial: string): SessionDoc {
  const serials = { ...doc.sensor_serials, [position]: serial.trim() ? serial : null };
  return { ...doc, sensor_serials: serials };
}
