/**
 * Ground contact (issue 12, item 6): accelerometers measure each bone's direction, not where
 * the body is, so the root's height is an assumption. Where the skeleton has legs, the lowest
 * point of the body (a foot, or a hand when crawling) touches the ground, z = 0, in every frame:
 * a walk walks on the grid instead of floating at the template's root height. Without legs the
 * root stays where the rig puts it. The session document's `ground_contact` switches it (null:
 * on where the rig has legs).
 *
 * Python twin: server/accmocap/mocap/ground.py (shared/vectors/mocap.ground_lift).
 */

const LEG_BONE = /thigh|shin|leg|foot|calf/i;

/** Whether a rig stands on legs (a bone named thigh, shin, leg, foot or calf). */
export function hasLegs(boneNames: readonly string[]): boolean {
  return boneNames.some((n) => LEG_BONE.test(n));
}

/** The document's `ground_contact` (true, false, or null: where the rig has legs). */
export function groundContactOn(
  setting: boolean | null | undefined,
  boneNames: readonly string[],
): boolean {
  return setting === null || setting === undefined ? hasLegs(boneNames) : setting;
}

/** How far (m) to raise one frame's body so its lowest joint is at z = 0 (start, end: 3 per
 * bone, as chainPositions writes them). */
export function groundLiftM(
  start: ArrayLike<number>,
  end: ArrayLike<number>,
  bones: number,
): number {
  let lowest = Infinity;
  for (let b = 0; b < bones; b++) {
    const zs = start[3 * b + 2] as number;
    const ze = end[3 * b + 2] as number;
    if (zs < lowest) lowest = zs;
    if (ze < lowest) lowest = ze;
  }
  return bones > 0 ? -lowest : 0;
}

/** Raise one frame's start and end in place so the lowest joint touches the ground; returns
 * the lift (m). Allocates nothing. */
export function ground(start: Float64Array, end: Float64Array, bones: number): number {
  const lift = groundLiftM(start, end, bones);
  for (let b = 0; b < bones; b++) {
    start[3 * b + 2] = (start[3 * b + 2] as number) + lift;
    end[3 * b + 2] = (end[3 * b + 2] as number) + lift;
  }
  return lift;
}
