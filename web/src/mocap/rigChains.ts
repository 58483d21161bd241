/**
 * The rig's topology for the calibration wizard: chains are runs of bones that are calibrated
 * together (several sensors per pose, DESIGN.md section 2, item 2), an arm or a leg from its
 * first bone to its last. A chain starts at a root, after a fork, or after a root held
 * differently in pose V (a torso or pelvis points up, its limbs hang down).
 */
import { POSE_V_GRAVITY_LIMB } from './mounting';

export interface TopologyBone {
  name: string;
  parent: string | null;
  expect_b: readonly number[]; // gravity in the limb frame in pose V
}

/** A bone whose pose V is not "bone down" (a torso, a pelvis: up). */
export function heldUpright(b: TopologyBone): boolean {
  return b.expect_b.some((x, i) => x !== POSE_V_GRAVITY_LIMB[i]);
}

/** The chains of a rig, in the rig's order; every bone is in exactly one. */
export function chainsOf<B extends TopologyBone>(bones: readonly B[]): B[][] {
  const children = (name: string) => bones.filter((b) => b.parent === name);
  const byName = (name: string | null) => bones.find((b) => b.name === name);
  const starts = bones.filter((b) => {
    if (b.parent === null) return true;
    const parent = byName(b.parent);
    return children(b.parent).length !== 1 || (parent?.parent === null && heldUpright(parent));
  });
  const chains: B[][] = [];
  for (const s of starts) {
    const chain = [s];
    let cur = s;
    for (;;) {
      const kids = children(cur.name);
      if (kids.length !== 1 || starts.includes(kids[0] as B)) break;
      cur = kids[0] as B;
      chain.push(cur);
    }
    chains.push(chain);
  }
  return chains;
}
