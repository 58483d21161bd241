/**
 * The TypeScript side of the mocap.* vectors (shared/vectors/README.md), spread into VECTOR_KINDS
 * in src/vectorKinds.ts. The Python twin adapters are in tests/python/test_vectors.py.
 */
import { DATA_SLOTS } from '../dsp/signal';
import { chainPositions } from './chain';
import { clipBoneQuats } from './clipPose';
import { bandedDtw, dtwPass, dtwWarpFromCurves, gradient, type Anchor } from './dtw';
import { polishedWarpFromCurves, softClip, type PolishedWarpOptions } from './dtwPolish';
import { autoPairs } from './autoPairs';
import { dtwFromCurves } from './dtwSpan';
import { UniformCubicSpline } from './cubicSpline';
import { groundLiftM } from './ground';
import { globalFromLimb } from './orientation';
import {
  angleDeg,
  hangingFraction,
  hangingProblem,
  limbFromSensor,
  mountingCalibration,
  toRows,
  type Vec3,
} from './mounting';
import { applyRangeCalibration, type RangeCalibrationJson } from './rangeCal';
import { accelErrorG, reliability } from './reliability';
import { lowpassCausal, lowpassZeroPhase } from './smoothing';
import { mergePins, proposePairs } from './pairs';
import {
  boneSpecificForceG,
  findCurvePeaks,
  pointAccelMagnitudeMps2,
  pointSpecificForceG,
  sensorCurveG,
  turnCurve,
} from './peaks';
import { linearWarp, SmoothWarp, throughEnds } from './warp';
import { TwistTrack } from './twist';

type Input = Readonly<Record<string, unknown>>;
type Adapter = (input: Input) => Record<string, unknown>;

function numbers(input: Input, key: string): number[] {
  const v = input[key];
  if (!Array.isArray(v) || !v.every((x) => typeof x === 'number')) {
    throw new Error(`vector input "${key}" is not a list of numbers`);
  }
  return v as number[];
}

function rows(input: Input, key: string): number[][] {
  const v = input[key];
  if (
    !Array.isArray(v) ||
    !v.every((r) => Array.isArray(r) && r.every((x) => typeof x === 'number'))
  ) {
    throw new Error(`vector input "${key}" is not a list of rows of numbers`);
  }
  return v as number[][];
}

function num(input: Input, key: string): number {
  const v = input[key];
  if (typeof v !== 'number') throw new Error(`vector input "${key}" is not a number`);
  return v;
}

const vec3 = (r: number[] | undefined): Vec3 => [r?.[0] ?? NaN, r?.[1] ?? NaN, r?.[2] ?? NaN];

const limbFromSensorVector: Adapter = (input) => {
  const a = rows(input, 'a');
  const b = rows(input, 'b');
  const ea = rows(input, 'expect_a');
  const eb = rows(input, 'expect_b');
  return {
    R_limb_from_sensor: a.map((ai, i) => toRows(limbFromSensor(ai, b[i] ?? [], ea[i], eb[i]))),
    angle_ab_deg: a.map((ai, i) => angleDeg(ai, b[i] ?? [])),
  };
};

const mountingCalibrationVector: Adapter = (input) => {
  const c = mountingCalibration(
    rows(input, 'samples_a').flat(),
    rows(input, 'samples_b').flat(),
    vec3(numbers(input, 'expect_a')),
    vec3(numbers(input, 'expect_b')),
  );
  // the calibration exactly as the session document stores it (accmocap.session.document)
  return { ...c };
};

const globalFromLimbVector: Adapter = (input) => {
  const a = rows(input, 'a_limb');
  const twist = numbers(input, 'twist_rad');
  return {
    R: a.map((r, i) =>
      globalFromLimb(r[0] ?? NaN, r[1] ?? NaN, r[2] ?? NaN, twist[i] ?? 0, new Float64Array(9)),
    ),
  };
};

const twistAtVector: Adapter = (input) => {
  const kt = numbers(input, 'key_t_s');
  const kv = numbers(input, 'key_rad');
  const track = new TwistTrack(kt.map((t_s, i) => ({ t_s, twist_rad: kv[i] ?? NaN })));
  return { twist_rad: numbers(input, 't_s').map((t) => track.at(t)) };
};

const chainPositionsVector: Adapter = (input) => {
  const parents = numbers(input, 'parents');
  const shape = {
    parents,
    lengthM: numbers(input, 'length_m'),
    offsetM: rows(input, 'offset_m').flat(),
    rootM: numbers(input, 'root_m'),
  };
  const B = parents.length;
  const start: Float64Array[] = [];
  const end: Float64Array[] = [];
  for (const R of rows(input, 'R')) {
    const s = new Float64Array(3 * B);
    const e = new Float64Array(3 * B);
    chainPositions(R, shape, s, e);
    start.push(s);
    end.push(e);
  }
  return { start, end };
};

const lowpassVector: Adapter = (input) => {
  const x = numbers(input, 'x');
  const fc = num(input, 'cutoff_hz');
  const fs = num(input, 'frame_hz');
  return {
    causal: lowpassCausal(Float64Array.from(x), fc, fs),
    zero_phase: lowpassZeroPhase(Float64Array.from(x), fc, fs),
  };
};

const reliabilityVector: Adapter = (input) => {
  const a = rows(input, 'a');
  return {
    reliability: a.map((r) => reliability(r[0] ?? NaN, r[1] ?? NaN, r[2] ?? NaN)),
    accel_error_g: a.map((r) => accelErrorG(r[0] ?? NaN, r[1] ?? NaN, r[2] ?? NaN)),
  };
};

const rangeApplyVector: Adapter = (input) => {
  const values = rows(input, 'values');
  const flat = Float64Array.from(values.flat());
  const C = DATA_SLOTS;
  applyRangeCalibration(input.calibration as RangeCalibrationJson, flat, C);
  return { values_g: values.map((_, i) => flat.subarray(C * i, C * i + C)) };
};

const clipBoneRotationVector: Adapter = (input) => {
  const dirs = rows(input, 'rest_dir');
  const q = rows(input, 'quat_xyzw');
  const joints = dirs.map((_, j) => `j${j}`);
  const bones = dirs.map((_, j) => `b${j}`);
  const { quat } = clipBoneQuats(
    { fps: 1, joints, restDirM: dirs.flat(), quatXyzw: q.flat() },
    Object.fromEntries(joints.map((j, k) => [j, bones[k] as string])),
    bones,
  );
  const R = dirs.map((_, b) => {
    const x = quat[4 * b] as number;
    const y = quat[4 * b + 1] as number;
    const z = quat[4 * b + 2] as number;
    const w = quat[4 * b + 3] as number;
    return [
      1 - 2 * (y * y + z * z),
      2 * (x * y - z * w),
      2 * (x * z + y * w),
      2 * (x * y + z * w),
      1 - 2 * (x * x + z * z),
      2 * (y * z - x * w),
      2 * (x * z - y * w),
      2 * (y * z + x * w),
      1 - 2 * (x * x + y * y),
    ];
  });
  return { R };
};

const hangingProblemVector: Adapter = (input) => {
  const bones = input.bone as string[];
  const Rs = rows(input, 'R_limb_from_sensor');
  const eb = rows(input, 'expect_b');
  const a = rows(input, 'a');
  const axis = (k: number) => a.map((r) => r[k] ?? NaN);
  const fractions = Rs.map((R) => hangingFraction(R, axis(0), axis(1), axis(2), a.length));
  return {
    hanging_fraction: fractions,
    problem: fractions.map((f, i) => hangingProblem(bones[i] ?? '', vec3(eb[i]), f)),
  };
};

const groundLiftVector: Adapter = (input) => {
  const end = rows(input, 'end');
  const B = num(input, 'bones');
  return { lift_m: rows(input, 'start').map((s, i) => groundLiftM(s, end[i] ?? [], B)) };
};

const accelCurvesVector: Adapter = (input) => {
  const p = rows(input, 'p_m').flat();
  const fs = num(input, 'frame_hz');
  return {
    sensor_g: sensorCurveG(rows(input, 'a_g').flat()),
    accel_mps2: pointAccelMagnitudeMps2(p, fs),
    specific_force_g: pointSpecificForceG(p, fs),
  };
};

const turnCurvesVector: Adapter = (input) => {
  const fs = num(input, 'frame_hz');
  const th = num(input, 'turn_hz');
  const sh = num(input, 'smooth_hz');
  const f = boneSpecificForceG(rows(input, 'p_m').flat(), rows(input, 'bone_rot').flat(), fs);
  const asRows = Array.from({ length: f.length / 3 }, (_, i) =>
    Array.from(f.subarray(3 * i, 3 * i + 3)),
  );
  return {
    bone_force_g: asRows,
    bone_turn: turnCurve(f, fs, th, sh),
    sensor_turn: turnCurve(rows(input, 'a_g').flat(), fs, th, sh),
  };
};

const peaksVector: Adapter = (input) => {
  const pk = findCurvePeaks(numbers(input, 'x'), num(input, 'frame_hz'), undefined, {
    smoothHz: num(input, 'smooth_hz'),
    minSpacingS: num(input, 'min_spacing_s'),
    noiseFactor: num(input, 'noise_factor'),
    relativeProminence: num(input, 'relative_prominence'),
    minProminence: num(input, 'min_prominence'),
  });
  return {
    index: pk.index,
    t_s: pk.tS,
    height: pk.height,
    prominence: pk.prominence,
    noise_floor: pk.noiseFloor,
    threshold: pk.threshold,
  };
};

const warpVector: Adapter = (input) => {
  const kt = numbers(input, 'take_t');
  const ks = numbers(input, 'source_t');
  const smooth = new SmoothWarp(kt, ks);
  const t = numbers(input, 't');
  return { linear: t.map((x) => linearWarp(kt, ks, x)), smooth: t.map((x) => smooth.at(x)) };
};

const throughEndsVector: Adapter = (input) => {
  const k = throughEnds(
    numbers(input, 'take_t'),
    numbers(input, 'source_t'),
    numbers(input, 'dense_t'),
    numbers(input, 'dense_s'),
  );
  const smooth = new SmoothWarp(k.takeT, k.sourceT);
  const t = numbers(input, 't');
  return {
    take_t: k.takeT,
    source_t: k.sourceT,
    linear: t.map((x) => linearWarp(k.takeT, k.sourceT, x)),
    smooth: t.map((x) => smooth.at(x)),
  };
};

const proposePairsVector: Adapter = (input) => {
  const ta = numbers(input, 'take_t');
  const tb = numbers(input, 'anim_t');
  const pr = proposePairs(
    ta,
    numbers(input, 'take_prominence'),
    tb,
    numbers(input, 'anim_prominence'),
    num(input, 'tolerance_s'),
  );
  const proposed = pr.map(([i, j]): [number, number] => [ta[i] ?? NaN, tb[j] ?? NaN]);
  const pins = rows(input, 'pins').map((r): [number, number] => [r[0] ?? NaN, r[1] ?? NaN]);
  const merged = mergePins(proposed, pins, num(input, 'min_gap_s'));
  return {
    take_index: pr.map(([i]) => i),
    anim_index: pr.map(([, j]) => j),
    merged_take_t: merged.map((m) => m.take_t),
    merged_source_t: merged.map((m) => m.source_t),
    merged_pinned: merged.map((m) => m.pinned),
  };
};

/** numpy.interp(x, xp, fp) at one x (xp increasing, ends held). */
function interp(x: number, xp: readonly number[], fp: readonly number[]): number {
  const n = xp.length;
  if (x <= (xp[0] ?? NaN)) return fp[0] ?? NaN;
  if (x >= (xp[n - 1] ?? NaN)) return fp[n - 1] ?? NaN;
  let lo = 0;
  let hi = n - 1;
  while (hi - lo > 1) {
    const mid = (lo + hi) >> 1;
    if ((xp[mid] ?? NaN) <= x) lo = mid;
    else hi = mid;
  }
  const x0 = xp[lo] ?? NaN;
  const f0 = fp[lo] ?? NaN;
  return f0 + (((fp[lo + 1] ?? NaN) - f0) * (x - x0)) / ((xp[lo + 1] ?? NaN) - x0);
}

const pairsOf = (r: number[][]): Anchor[] => r.map((p): Anchor => [p[0] ?? NaN, p[1] ?? NaN]);

const dtwVector: Adapter = (input) => {
  const t = numbers(input, 't');
  const m = rows(input, 'measured');
  const c = rows(input, 'synthesised');
  const src = numbers(input, 'source_t');
  const S = num(input, 'duration_s');
  const pins = pairsOf(rows(input, 'pins'));
  const clipT = numbers(input, 'clip_t');
  const clip = rows(input, 'clip');
  // the clip "resynthesised" under a warp: its curves interpolated at the source times
  const shown = (s: Float64Array): Float64Array[] =>
    clip.map((ch) => s.map((x) => interp(x, clipT, ch)));
  const band = num(input, 'band');
  const penalty = num(input, 'step_penalty');
  const endS = input['latest_end_s'];
  const endRow = input['latest_end_row'];
  const ends = typeof endRow === 'number' ? { latestEnd: endRow } : {};
  const bound = typeof endS === 'number' ? { latestEndS: endS } : {};
  const one = dtwPass(
    t,
    m,
    c,
    src,
    S,
    pairsOf(rows(input, 'pin_rows')),
    band,
    penalty,
    num(input, 'smooth_hz'),
    ends,
  );
  const knots = dtwWarpFromCurves(t, m, c, src, S, pins, num(input, 'band_s'), bound);
  const settled = dtwWarpFromCurves(t, m, c, src, S, pins, num(input, 'band_s'), {
    resynthesise: shown,
    ...bound,
  });
  return {
    offset: bandedDtw(m, c, band, pairsOf(rows(input, 'anchors')), penalty),
    pass_source_t: one.sourceT,
    pass_r0: one.r0,
    pass_r1: one.r1,
    knots_take_t: knots.takeT,
    knots_source_t: knots.sourceT,
    settled_take_t: settled.takeT,
    settled_source_t: settled.sourceT,
    passes: settled.passes,
  };
};

const dtwPolishVector: Adapter = (input) => {
  const t = numbers(input, 't');
  const clipT = numbers(input, 'clip_t');
  const clip = rows(input, 'clip');
  const pace = num(input, 'pace');
  // the clip's curves at the source times, scaled by the warp's speed squared (the vectors'
  // stand-in for resynthesis; generate_retime.py polish_shown)
  const shown = (s: Float64Array): Float64Array[] => {
    const g = gradient(s, t);
    return clip.map((ch) =>
      s.map((x, i) => 2 * interp(x, clipT, ch) * ((g[i] as number) / pace) ** 2),
    );
  };
  const lo = input['earliest_start_s'];
  const hi = input['latest_end_s'];
  const options: PolishedWarpOptions = {};
  if (typeof lo === 'number') options.earliestStartS = lo;
  if (typeof hi === 'number') options.latestEndS = hi;
  const eases = input['eases'];
  if (Array.isArray(eases)) options.eases = [eases[0] === true, eases[1] === true];
  const beyond = input['rest_beyond_s'];
  if (typeof beyond === 'number') options.restBeyondS = beyond;
  const r = polishedWarpFromCurves(
    t,
    rows(input, 'measured'),
    numbers(input, 'source_t'),
    num(input, 'duration_s'),
    pairsOf(rows(input, 'pins')),
    shown,
    options,
  );
  return { knots_take_t: r.takeT, knots_source_t: r.sourceT, passes: r.passes };
};

const dtwSpanVector: Adapter = (input) => {
  const t = numbers(input, 't');
  const clipT = numbers(input, 'clip_t');
  const clip = rows(input, 'clip');
  const pace = num(input, 'pace');
  const shown = (s: Float64Array): Float64Array[] => {
    const g = gradient(s, t);
    return clip.map((ch) =>
      s.map((x, i) => 2 * interp(x, clipT, ch) * ((g[i] as number) / pace) ** 2),
    );
  };
  const r = dtwFromCurves(
    t,
    rows(input, 'measured'),
    num(input, 'duration_s'),
    pairsOf(rows(input, 'pins')),
    shown,
    clip,
    num(input, 'key_hz'),
    Array.isArray(input['eases'])
      ? {
          eases: [input['eases'][0] === true, input['eases'][1] === true],
          restBeyondS: typeof input['rest_beyond_s'] === 'number' ? input['rest_beyond_s'] : 0,
        }
      : {},
  );
  return {
    knots_take_t: r.takeT,
    knots_source_t: r.sourceT,
    passes: r.passes,
    spans: r.spans.map((x) => [...x]),
    earliest_start_row: r.ends.earliestStart ?? -1,
    latest_end_row: r.ends.latestEnd ?? -1,
    span: [...r.span],
  };
};

const autoPairsVector: Adapter = (input) => {
  const t = numbers(input, 't');
  const clipT = numbers(input, 'clip_t');
  const clip = rows(input, 'clip');
  const pace = num(input, 'pace');
  const shown = (s: Float64Array): Float64Array[] => {
    const g = gradient(s, t);
    return clip.map((ch) =>
      softClip(s.map((x, i) => 2 * interp(x, clipT, ch) * ((g[i] as number) / pace) ** 2)),
    );
  };
  const by = input['placed_by'];
  const pairs = autoPairs(
    t,
    rows(input, 'measured'),
    shown,
    num(input, 'rate_hz'),
    num(input, 'duration_s'),
    num(input, 'start_s'),
    num(input, 'end_s'),
    pairsOf(rows(input, 'pins')),
    Array.isArray(by) ? Float64Array.from(by as number[]) : null,
  );
  return {
    take_t: pairs.map((p) => p.take_t),
    source_t: pairs.map((p) => p.source_t),
    pinned: pairs.map((p) => p.pinned),
  };
};

const cubicSplineVector: Adapter = (input) => {
  const y = rows(input, 'y');
  const cols = (y[0] ?? []).length;
  const spline = new UniformCubicSpline(y.flat(), cols, num(input, 'rate_hz'));
  const one = new Float64Array(cols);
  return {
    values: numbers(input, 'x').map((x) => {
      spline.at(x, one);
      return Array.from(one);
    }),
  };
};

/** kind -> adapter, one line per kind. */
export const MOCAP_VECTOR_KINDS: Readonly<Record<string, Adapter>> = {
  'mocap.limb_from_sensor': limbFromSensorVector,
  'mocap.mounting_calibration': mountingCalibrationVector,
  'mocap.global_from_limb': globalFromLimbVector,
  'mocap.twist_at': twistAtVector,
  'mocap.chain_positions': chainPositionsVector,
  'mocap.lowpass': lowpassVector,
  'mocap.reliability': reliabilityVector,
  'mocap.range_apply': rangeApplyVector,
  'mocap.clip_bone_rotation': clipBoneRotationVector,
  'mocap.hanging_problem': hangingProblemVector,
  'mocap.ground_lift': groundLiftVector,
  'mocap.accel_curves': accelCurvesVector,
  'mocap.peaks': peaksVector,
  'mocap.warp': warpVector,
  'mocap.through_ends': throughEndsVector,
  'mocap.propose_pairs': proposePairsVector,
  'mocap.dtw': dtwVector,
  'mocap.dtw_polish': dtwPolishVector,
  'mocap.dtw_span': dtwSpanVector,
  'mocap.auto_pairs': autoPairsVector,
  'mocap.cubic_spline': cubicSplineVector,
  'mocap.turn_curves': turnCurvesVector,
};
