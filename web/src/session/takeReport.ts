/**
 * What a take says about itself, for the session page (issue 12, items 4 and 5): a bone whose
 * calibration makes it hang where its pose V stands it upright (the calibration is refused:
 * mocap/mounting.ts, hangingProblem), and which limb's frames are unreliable, how much, and what
 * to do about it: the red on the timeline explained where it shows.
 */
import { hangingFraction, hangingProblem, type Vec3 } from '../mocap/mounting';
import { RELIABLE_THRESHOLD, UNRELIABLE_ERROR_G, reliability } from '../mocap/reliability';
import { solveBones, type SessionDoc } from './document';

export interface LimbReliability {
  bone: string;
  unreliable: number; // fraction of the take's frames, 0..1
}

export interface TakeReport {
  /** One sentence per bone whose calibration reads upside down against its prompt. */
  posture: { bone: string; problem: string }[];
  /** Per bone with a sensor, most unreliable first. */
  limbs: LimbReliability[];
}

export function takeReport(
  doc: SessionDoc,
  columns: readonly ArrayLike<number>[],
  n: number,
): TakeReport {
  const bones = doc.rig?.bones ?? [];
  const solve = solveBones(doc);
  const posture: TakeReport['posture'] = [];
  const limbs: LimbReliability[] = [];
  bones.forEach((b, k) => {
    const s = solve[k]?.sensor ?? -1;
    const x = columns[3 * s];
    const y = columns[3 * s + 1];
    const z = columns[3 * s + 2];
    if (s < 0 || !x || !y || !z || n === 0) return;
    const f = hangingFraction(solve[k]?.R_limb_from_sensor ?? [], x, y, z, n);
    const problem = hangingProblem(b.name, b.expect_b as Vec3, f);
    if (problem) posture.push({ bone: b.name, problem });
    let bad = 0;
    for (let i = 0; i < n; i++) {
      if (reliability(x[i] as number, y[i] as number, z[i] as number) < RELIABLE_THRESHOLD) bad++;
    }
    limbs.push({ bone: b.name, unreliable: bad / n });
  });
  limbs.sort((a, b) => b.unreliable - a.unreliable);
  return { posture, limbs };
}

/** The sentence under the timeline: what the red means, which limb, what to do. */
export function reliabilityText(report: TakeReport, reliableShare: number): string {
  const pct = (f: number) => `${Math.round(100 * f)} %`;
  const worst = report.limbs.filter((l) => l.unreliable >= 0.05).slice(0, 2);
  const base = `${pct(reliableShare)} of frames reliable.`;
  if (!worst.length)
    return `${base} Red on the timeline marks frames where a sensor felt more than gravity.`;
  const where = worst.map(
    (l) => `${l.bone.replaceAll('_', ' ')} (${pct(l.unreliable)} of its frames)`,
  );
  return (
    `${base} Red marks frames where a sensor felt more than gravity (|a| off 1 g by over ` +
    `${(UNRELIABLE_ERROR_G * (1 - RELIABLE_THRESHOLD)).toFixed(2)} g): its bone's direction is ` +
    `a guess there. Most of it: ${where.join(', ')}. Move that limb slower, or pause there, ` +
    'when you record again.'
  );
}
