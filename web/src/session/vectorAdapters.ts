/**
 * The TypeScript side of the session.* vectors (shared/vectors/generate_session.py): the web
 * reads a document Python wrote, and builds one the server's model must read unchanged. The
 * Python twin is tests/python/session_twin.py. Spread into VECTOR_KINDS in src/vectorKinds.ts.
 */
import { mountingCalibration, stillnessG, type Vec3 } from '../mocap/mounting';
import { TwistTrack } from '../mocap/twist';
import {
  emptyDocument,
  keysOf,
  mountingQualityText,
  playedTake,
  solveBones,
  withMountings,
  withSerial,
  withTake,
  withTwistKey,
  type Position,
  type Rig,
  type SessionDoc,
  type TakeRole,
} from './document';

type Input = Readonly<Record<string, unknown>>;
type Adapter = (input: Input) => Record<string, unknown>;

const ROLES: readonly TakeRole[] = ['range_sweep', 'mounting_calibration', 'motion'];

/** What the session page and the wizard read from a stored document. */
const readVector: Adapter = (input) => {
  // the server's answer as the web receives it: typed by the generated schema, no conversion
  const doc = input.document as SessionDoc;
  const tS = input.t_s as number[];
  const bones = doc.rig?.bones ?? [];
  const solve = solveBones(doc);
  const calibrated = bones.flatMap((b) => {
    const c = doc.mounting_calibrations[b.name];
    return c ? [{ name: b.name, c }] : [];
  });
  return {
    bones: bones.map((b) => b.name),
    sensor: solve.map((s) => s.sensor),
    R_limb_from_sensor: solve.map((s) => Array.from(s.R_limb_from_sensor)),
    stillness_g: calibrated.map(({ c }) => stillnessG(c)),
    quality: calibrated.map(({ name, c }) => mountingQualityText(name, c)),
    twist_rad: bones.map((b) => {
      const track = new TwistTrack(keysOf(doc, b.name));
      return tS.map((t) => track.at(t));
    }),
    played_take: playedTake(doc),
    takes_by_role: Object.fromEntries(
      ROLES.map((r) => [r, doc.takes.filter((t) => t.role === r).map((t) => t.recording_id)]),
    ),
    clip_bone_map: doc.clips.map((c) => c.bone_map),
    comments: doc.comments.map((c) => c.text),
  };
};

interface PoseInput {
  bone: string;
  samples_a: number[][];
  samples_b: number[][];
}

/** A document as the web builds one, edit by edit. */
const writeVector: Adapter = (input) => {
  const rig = input.rig as Rig;
  let doc: SessionDoc = { ...emptyDocument(input.name as string), rig };
  const assignment = input.assignment as Record<string, Position>;
  doc = {
    ...doc,
    sensor_assignment: Object.fromEntries(
      Object.entries(assignment).map(([bone, position]) => [bone, { position }]),
    ),
  };
  for (const [p, serial] of Object.entries(input.serials as Record<string, string>)) {
    doc = withSerial(doc, p as Position, serial);
  }
  const computed = Object.fromEntries(
    (input.poses as PoseInput[]).map((pose) => {
      const bone = rig.bones.find((b) => b.name === pose.bone);
      if (!bone) throw new Error(`vector pose for ${pose.bone}: no such bone`);
      const c = mountingCalibration(
        pose.samples_a.flat(),
        pose.samples_b.flat(),
        bone.expect_a as Vec3,
        bone.expect_b as Vec3,
      );
      return [pose.bone, c];
    }),
  );
  doc = withMountings(doc, computed);
  for (const k of input.twist_keys as { bone: string; t_s: number; twist_rad: number }[]) {
    doc = withTwistKey(doc, k.bone, k.t_s, k.twist_rad);
  }
  for (const t of input.takes as { recording_id: string; role: TakeRole }[]) {
    doc = withTake(doc, t.recording_id, t.role);
  }
  doc = { ...doc, active_take: input.active_take as string };
  return { document: doc };
};

/** kind -> adapter, one line per kind. */
export const SESSION_VECTOR_KINDS: Readonly<Record<string, Adapter>> = {
  'session.read': readVector,
  'session.write': writeVector,
};
