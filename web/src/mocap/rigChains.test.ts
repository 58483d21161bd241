import { describe, expect, it } from 'vitest';
import { TEMPLATES, type Rig } from '../session/document';
import { chainsOf } from './rigChains';

const names = (rig: Rig) => chainsOf(rig.bones).map((c) => c.map((b) => b.name));

describe('chainsOf', () => {
  it('splits each template into the chains the wizard calibrates together', () => {
    expect(names(TEMPLATES.upper_body!.rig)).toEqual([
      ['torso'],
      ['right_upper_arm', 'right_forearm'],
      ['left_upper_arm', 'left_forearm'],
    ]);
    expect(names(TEMPLATES.one_arm!.rig)).toEqual([['upper_arm', 'forearm', 'hand']]);
    expect(names(TEMPLATES.legs!.rig)).toEqual([
      ['pelvis'],
      ['right_thigh', 'right_shin'],
      ['left_thigh', 'left_shin'],
    ]);
  });

  it('starts a chain after a root held upright, even with one child', () => {
    const V = [1, 0, 0];
    const UP = [-1, 0, 0];
    const bones = [
      { name: 'spine', parent: null, expect_b: UP },
      { name: 'neck', parent: 'spine', expect_b: V },
      { name: 'head', parent: 'neck', expect_b: V },
    ];
    expect(chainsOf(bones).map((c) => c.map((b) => b.name))).toEqual([['spine'], ['neck', 'head']]);
    bones[0]!.expect_b = V; // hanging like its child: one chain
    expect(chainsOf(bones)).toHaveLength(1);
  });
});
