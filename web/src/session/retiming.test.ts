/** Retiming in the document: what the peak timeline saves and proposes. */
import { describe, expect, it } from 'vitest';
import { emptyDocument, type Clip, type Retiming, type SessionDoc } from './document';
import { peakTimeline } from '../mocap/peakTimeline';
import {
  knotsOverSpan,
  pairsInputs,
  proposeFor,
  retimedClip,
  retimeStateOf,
  sensorBones,
  spanOf,
  timeMapFresh,
  timeMapOf,
  warpInputs,
  withDtwMap,
  withRetiming,
} from './retiming';
import { dtwAligning } from '../ui/ClipPanel';

const CLIP: Clip = {
  id: 'c1',
  name: 'slow.bvh',
  format: 'bvh',
  fps: 30,
  frames: 301,
  duration_s: 10,
  joints: ['RightArm', 'RightForeArm'],
  bone_map: { RightArm: 'right_upper_arm', RightForeArm: 'right_forearm' },
  time_map: null,
};

function doc(): SessionDoc {
  const d = emptyDocument('s');
  d.sensor_assignment = {
    right_upper_arm: { position: 's1' },
    right_forearm: { position: 's2' },
    torso: { position: 's3' },
  } as SessionDoc['sensor_assignment'];
  return { ...d, clips: [CLIP], takes: [{ recording_id: 'take1', role: 'motion' }] };
}

describe('retiming in the document', () => {
  it('compares each bone that has a sensor and a clip joint', () => {
    const d = doc();
    expect(sensorBones(d, CLIP).map((b) => [b.bone, b.sensor])).toEqual([
      ['right_upper_arm', 0],
      ['right_forearm', 1],
    ]);
  });

  it('saves the pairs and method and writes the time map playback and export read', () => {
    const span = { startS: 2, endS: 7, durationS: 10 };
    const pairs = [
      { take_t: 3, source_t: 4, pinned: true },
      { take_t: 5, source_t: 6, pinned: false },
    ];
    const map = timeMapOf(pairs, 'linear', span);
    expect(map).toEqual({ take_t: [2, 3, 5, 7], source_t: [0, 4, 6, 10] });
    let d = withRetiming(doc(), 'c1', 'take1', peakTimeline(pairs), map);
    expect(d.retiming).toHaveLength(1);
    expect(d.retiming[0]?.pairs).toEqual(pairs);
    expect(d.clips[0]?.time_map).toEqual({
      take: 'take1',
      method: 'linear',
      ...map,
      inputs: warpInputs(d, CLIP, d.retiming[0] as Retiming),
    });
    expect(timeMapFresh(d, 'c1', 'take1')).toBe(true);
    expect(retimedClip(d, 'take1')).toBe('c1');
    expect(retimedClip(d, 'other')).toBeNull();
    d = withRetiming(
      d,
      'c1',
      'take1',
      peakTimeline(pairs.slice(1), { method: 'smooth' }),
      timeMapOf(pairs, 'smooth', span),
    );
    expect(d.retiming).toHaveLength(1); // replaced, not added
    expect(d.retiming[0]?.method).toBe('smooth');
  });

  it('compares the sensors the user chose, on the bones they chose', () => {
    const d = doc();
    const rides = [
      { bone: 'torso', sensor: 4 },
      { bone: 'right_forearm', sensor: 0 },
    ];
    expect(sensorBones(d, CLIP, rides).map((b) => [b.bone, b.position])).toEqual([
      ['torso', 's5'],
      ['right_forearm', 's1'],
    ]);
  });

  it('keeps the span, the method and the sensor pairs, and loads an old document', () => {
    const state = peakTimeline([{ take_t: 3, source_t: 4, pinned: true }], {
      method: 'dtw',
      span: { startS: 2, endS: 6 },
      sensorPairs: [{ bone: 'torso', sensor: 2 }],
    });
    const span = spanOf(state.span, 0, 9, 10);
    expect(span).toEqual({ startS: 2, endS: 6, durationS: 10 });
    const map = timeMapOf(state.pairs, 'linear', span);
    expect(map.take_t[0]).toBe(2); // the map, hence playback and export, covers the span
    expect(map.take_t.at(-1)).toBe(6);
    const d = withRetiming(doc(), 'c1', 'take1', state, map);
    const r = d.retiming[0];
    expect(r).toMatchObject({
      start_s: 2,
      end_s: 6,
      sensor_pairs: [{ bone: 'torso', position: 's3' }],
    });
    expect(retimeStateOf(r as NonNullable<typeof r>)).toEqual({
      pairs: state.pairs,
      method: 'dtw',
      span: { startS: 2, endS: 6 },
      sensorPairs: [{ bone: 'torso', sensor: 2 }],
    });
    // a document saved before the span existed: the whole take
    const old = {
      clip: 'c1',
      take: 'take1',
      pairs: [],
      method: 'linear' as const,
      sensor_pairs: [],
    };
    const loaded = retimeStateOf({ ...old, start_s: null, end_s: null });
    expect(loaded.span).toBeNull();
    expect(spanOf(loaded.span, 0.5, 9, 10)).toEqual({ startS: 0.5, endS: 9, durationS: 10 });
  });

  it('carries a dtw map to the ends of a chosen span', () => {
    const span = { startS: 2, endS: 6, durationS: 10 };
    // dtw held the still clip's first frame until 2.5 s and reached its last at 5.5 s
    const knots = { takeT: [2.5, 4, 5.5], sourceT: [0, 5, 10] };
    expect(knotsOverSpan(knots, span)).toEqual({
      takeT: [2, 2.5, 4, 5.5, 6],
      sourceT: [0, 0, 5, 10, 10],
    });
    const exact = { takeT: [2, 4, 6], sourceT: [0, 5, 10] };
    expect(knotsOverSpan(exact, span)).toEqual(exact);
  });

  it('proposes pairs for a clip slowed 2× with a drift, and keeps away from a pin', () => {
    const takeT = [1, 1.6, 2.4, 3.1, 3.9, 4.4, 5.2];
    const slow = (t: number) => 2 * (t - 0.5) + 0.15 * Math.sin(t); // source s at take t
    const clipT = takeT.map(slow);
    const one = (n: number) => Array.from({ length: n }, () => 1);
    const span = { startS: 0.5, endS: 6, durationS: slow(6) };
    const got = proposeFor(
      { tS: takeT, prominence: one(7) },
      { tS: clipT, prominence: one(7) },
      span,
    );
    expect(got.map(([t]) => t)).toEqual(takeT);
    got.forEach(([t, s]) => expect(s).toBeCloseTo(slow(t), 12));
  });

  describe('a dtw edit is saved at once, its warp when it arrives (the inputs hashed)', () => {
    const span = { startS: 0, endS: 8, durationS: 10 };
    const pairs = [{ take_t: 3, source_t: 4, pinned: true }];
    const linear = timeMapOf(pairs, 'linear', span);
    const dtwMap = { take_t: [0, 1, 3, 5, 8], source_t: [0, 1.1, 4, 6.5, 10] };
    const edited = () =>
      withRetiming(doc(), 'c1', 'take1', peakTimeline(pairs, { method: 'dtw' }), linear, false);

    it('saves the edit with a stand-in map that is stale until the dtw map arrives', () => {
      const d = edited();
      expect(d.retiming[0]?.method).toBe('dtw');
      expect(d.retiming[0]?.pairs).toEqual(pairs);
      expect(d.clips[0]?.time_map?.method).toBe('linear');
      expect(d.clips[0]?.time_map?.inputs).toBeNull();
      expect(timeMapFresh(d, 'c1', 'take1')).toBe(false); // a reload aligns again
      const inputs = warpInputs(d, CLIP, d.retiming[0] as Retiming);
      const done = withDtwMap(d, 'c1', 'take1', inputs, dtwMap);
      expect(done?.clips[0]?.time_map).toEqual({ take: 'take1', method: 'dtw', ...dtwMap, inputs });
      expect(done && timeMapFresh(done, 'c1', 'take1')).toBe(true);
      expect(done?.retiming).toEqual(d.retiming); // the edit itself untouched
    });

    it("keeps the clip's export waiting until the dtw map is saved (the server refuses the stand-in)", () => {
      const d = edited();
      const clipOf = (x: SessionDoc) => x.clips[0] as Clip;
      expect(dtwAligning(d, clipOf(d))).toBe(true);
      const inputs = warpInputs(d, CLIP, d.retiming[0] as Retiming);
      const done = withDtwMap(d, 'c1', 'take1', inputs, dtwMap) as SessionDoc;
      expect(dtwAligning(done, clipOf(done))).toBe(false);
      const linearEdit = withRetiming(doc(), 'c1', 'take1', peakTimeline(pairs), linear);
      expect(dtwAligning(linearEdit, clipOf(linearEdit))).toBe(false);
    });

    it('every input of the warp makes the map stale: a pair, the span, the sensors, the method', () => {
      const d = edited();
      const r = d.retiming[0] as Retiming;
      const h = warpInputs(d, CLIP, r);
      expect(warpInputs(structuredClone(d), CLIP, structuredClone(r))).toBe(h); // a reload
      const changed: Retiming[] = [
        { ...r, pairs: [{ ...pairs[0], source_t: 4.01 } as Retiming['pairs'][0]] },
        { ...r, pairs: [{ ...pairs[0], pinned: false } as Retiming['pairs'][0]] },
        { ...r, start_s: 0.5, end_s: 8 },
        { ...r, method: 'smooth' },
        { ...r, sensor_pairs: [{ bone: 'torso', position: 's3' }] },
      ];
      for (const c of changed) expect(warpInputs(d, CLIP, c)).not.toBe(h);
      // another clip joint driving a bone
      const remapped = {
        ...CLIP,
        bone_map: { RightArm: 'right_forearm', RightForeArm: 'right_upper_arm' },
      };
      expect(warpInputs(d, remapped, r)).not.toBe(h);
      // the default rides follow the sensor assignment
      const moved = { ...d, sensor_assignment: { right_upper_arm: { position: 's4' } } };
      expect(warpInputs(moved as SessionDoc, CLIP, r)).not.toBe(h);
    });

    describe('unpinned pairs: dtw starts from its own pairs around the pins', () => {
      const pin = { take_t: 3, source_t: 4, pinned: true };
      const loose = { take_t: 5, source_t: 6, pinned: false };
      const dtwState = (ps: typeof pairs) => peakTimeline(ps, { method: 'dtw' as const });
      const aligned = () => {
        const d = withRetiming(doc(), 'c1', 'take1', dtwState([pin, loose]), linear, false);
        return withDtwMap(d, 'c1', 'take1', warpInputs(d, CLIP, d.retiming[0] as Retiming), dtwMap);
      };
      const edits: Array<[string, typeof pairs]> = [
        ['deleted', [pin]],
        ['moved', [pin, { ...loose, take_t: 5.4, source_t: 6.2 }]],
        ['added', [pin, loose, { take_t: 6.5, source_t: 8, pinned: false }]],
      ];

      it.each(edits)(
        'an unpinned pair %s keeps the saved dtw map, fresh: no new alignment',
        (_, ps) => {
          const done = aligned() as SessionDoc;
          expect(timeMapFresh(done, 'c1', 'take1')).toBe(true);
          const edited = withRetiming(done, 'c1', 'take1', dtwState(ps), linear, false);
          expect(edited.retiming[0]?.pairs).toEqual(ps); // the edit is saved
          expect(edited.clips[0]?.time_map).toEqual(done.clips[0]?.time_map); // the dtw map kept
          expect(timeMapFresh(edited, 'c1', 'take1')).toBe(true);
          expect(dtwAligning(edited, edited.clips[0] as Clip)).toBe(false); // export not held
        },
      );

      it('a pin moved, added, unpinned or deleted aligns again', () => {
        const done = aligned() as SessionDoc;
        const pinEdits: (typeof pairs)[] = [
          [{ ...pin, take_t: 3.2 }, loose],
          [pin, { ...loose, pinned: true }],
          [{ ...pin, pinned: false }, loose],
          [loose],
        ];
        for (const ps of pinEdits) {
          const edited = withRetiming(done, 'c1', 'take1', dtwState(ps), linear, false);
          expect(edited.clips[0]?.time_map?.method).toBe('linear'); // the stand-in
          expect(timeMapFresh(edited, 'c1', 'take1')).toBe(false);
        }
      });

      it('linear and smooth draw through every pair: an unpinned pair edited redraws them', () => {
        for (const method of ['linear', 'smooth'] as const) {
          const d = withRetiming(
            doc(),
            'c1',
            'take1',
            peakTimeline([pin, loose], { method }),
            timeMapOf([pin, loose], method, span),
          );
          const r = d.retiming[0] as Retiming;
          for (const [, ps] of edits) {
            expect(warpInputs(d, CLIP, { ...r, pairs: ps })).not.toBe(warpInputs(d, CLIP, r));
            const edited = withRetiming(
              d,
              'c1',
              'take1',
              peakTimeline(ps, { method }),
              timeMapOf(ps, method, span),
            );
            expect(edited.clips[0]?.time_map?.take_t).toEqual(timeMapOf(ps, method, span).take_t);
            expect(timeMapFresh(edited, 'c1', 'take1')).toBe(true);
            // the map of before is stale under the edited pairs
            const old = { ...edited, clips: d.clips };
            expect(timeMapFresh(old, 'c1', 'take1')).toBe(false);
          }
        }
      });

      it("dtw's refusal, the linear warp through the pairs, goes stale when any pair changes", () => {
        const d = withRetiming(doc(), 'c1', 'take1', dtwState([pin, loose]), linear, false);
        const inputs = warpInputs(d, CLIP, d.retiming[0] as Retiming);
        const refused = withDtwMap(d, 'c1', 'take1', inputs, linear, true) as SessionDoc;
        expect(refused.clips[0]?.time_map?.method).toBe('dtw');
        expect(timeMapFresh(refused, 'c1', 'take1')).toBe(true);
        const edited = withRetiming(refused, 'c1', 'take1', dtwState([pin]), linear, false);
        expect(timeMapFresh(edited, 'c1', 'take1')).toBe(false);
      });

      it('a dtw map saved with every pair hashed (before this) stays fresh until a pair changes', () => {
        const d = aligned() as SessionDoc;
        const r = d.retiming[0] as Retiming;
        const clip = d.clips[0] as Clip;
        const tm = clip.time_map as NonNullable<Clip['time_map']>;
        const old = {
          ...d,
          clips: [{ ...clip, time_map: { ...tm, inputs: pairsInputs(d, CLIP, r) } }],
        };
        expect(timeMapFresh(old, 'c1', 'take1')).toBe(true);
        const edited = withRetiming(old, 'c1', 'take1', dtwState([pin]), linear, false);
        expect(timeMapFresh(edited, 'c1', 'take1')).toBe(false);
      });
    });

    it('a dtw map that arrives after the retiming changed is not saved', () => {
      const d = edited();
      const inputs = warpInputs(d, CLIP, d.retiming[0] as Retiming);
      const later = withRetiming(
        d,
        'c1',
        'take1',
        peakTimeline([{ take_t: 3.5, source_t: 4, pinned: true }], { method: 'dtw' }),
        linear,
        false,
      );
      expect(withDtwMap(later, 'c1', 'take1', inputs, dtwMap)).toBeNull();
      const linearNow = {
        ...d,
        retiming: [{ ...(d.retiming[0] as Retiming), method: 'linear' as const }],
      };
      expect(withDtwMap(linearNow, 'c1', 'take1', inputs, dtwMap)).toBeNull();
    });

    it('is saved onto a document opened anew underneath (other edits kept), the retiming unchanged', () => {
      // the case the old save guarded by object identity: the document read again from the
      // server (a clip import reopens it) while dtw ran, equal but not the same objects
      const d = edited();
      const inputs = warpInputs(d, CLIP, d.retiming[0] as Retiming);
      const reopened: SessionDoc = { ...structuredClone(d), name: 'renamed elsewhere' };
      const done = withDtwMap(reopened, 'c1', 'take1', inputs, dtwMap);
      expect(done?.name).toBe('renamed elsewhere');
      expect(done?.clips[0]?.time_map?.method).toBe('dtw');
      expect(done && timeMapFresh(done, 'c1', 'take1')).toBe(true);
    });
  });
});
