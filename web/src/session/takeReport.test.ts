import { describe, expect, it } from 'vitest';
import { emptyDocument, templateRig, type SessionDoc } from './document';
import { reliabilityText, takeReport } from './takeReport';

type Row = [number, number, number];
const I_ROWS: [Row, Row, Row] = [
  [1, 0, 0],
  [0, 1, 0],
  [0, 0, 1],
];

function doc(): SessionDoc {
  const d = emptyDocument('t');
  d.rig = templateRig('upper_body');
  for (const [k, b] of d.rig.bones.entries()) {
    d.sensor_assignment[b.name] = {
      position: (['s1', 's2', 's3', 's4', 's5'] as const)[k] ?? 's1',
    };
    const pose = {
      mean: [0, 0, 1] as [number, number, number],
      std_g: 0,
      magnitude_error_g: 0,
      samples: 1,
    };
    d.mounting_calibrations[b.name] = {
      R_limb_from_sensor: I_ROWS,
      angle_ab_deg: 90,
      angle_error_deg: 0,
      pose_a: pose,
      pose_b: pose,
      expect_a: [0, 0, -1],
      expect_b: b.expect_b,
      problems: [],
      position: null,
      pose_a_span_s: null,
      pose_b_span_s: null,
    };
  }
  return d;
}

describe('takeReport', () => {
  const n = 100;
  // every sensor reads gravity along +x: the limbs hang, and so does the torso
  const columns = Array.from({ length: 15 }, (_, c) =>
    new Float64Array(n).fill(c % 3 === 0 ? 1 : 0),
  );
  // the right forearm (s3) shakes in the last 40 frames: 1.5 g
  for (let i = 60; i < n; i++) (columns[6] as Float64Array)[i] = 1.5;

  it('refuses the torso that hangs where its prompt stands it upright, not the arms', () => {
    const r = takeReport(doc(), columns, n);
    expect(r.posture).toEqual([
      {
        bone: 'torso',
        problem:
          'the torso reads as hanging in 100 % of the take: stand upright for this pose and calibrate it again',
      },
    ]);
  });

  it('names the unreliable limb and says what to do', () => {
    const r = takeReport(doc(), columns, n);
    expect(r.limbs[0]).toEqual({ bone: 'right_forearm', unreliable: 0.4 });
    const text = reliabilityText(r, 0.6);
    expect(text).toContain('60 % of frames reliable.');
    expect(text).toContain('right forearm (40 % of its frames)');
    expect(text).toContain('Move that limb slower, or pause there');
  });
});
