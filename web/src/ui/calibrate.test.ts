import { describe, expect, it } from 'vitest';
import { TEMPLATES, type Rig } from '../session/document';
import { chainsOf } from './CalibratePage';

const names = (rig: Rig) => chainsOf(rig).map((c) => c.map((b) => b.name));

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
});
