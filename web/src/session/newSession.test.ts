import { describe, expect, it } from 'vitest';
import { guessRole, sessionFromTakes } from './newSession';

describe('a new session from uploaded takes', () => {
  it('keeps each take in its role, plays the last motion take, and knows the board', () => {
    const doc = sessionFromTakes(
      'Walk',
      'legs',
      [
        { recordingId: 'a', role: 'range_sweep' },
        { recordingId: 'b', role: 'mounting_calibration' },
        { recordingId: 'c', role: 'motion' },
      ],
      { s1: 'x1', s2: 'x2', s3: ' x3 ', s4: 'x4' },
      'board-7',
    );
    expect(doc.board).toBe('board-7');
    expect(doc.name).toBe('Walk');
    expect(doc.rig?.template).toBe('legs');
    expect(doc.takes.map((t) => [t.recording_id, t.role])).toEqual([
      ['a', 'range_sweep'],
      ['b', 'mounting_calibration'],
      ['c', 'motion'],
    ]);
    expect(doc.active_take).toBe('c');
    expect(doc.sensor_serials).toEqual({ s1: 'x1', s2: 'x2', s3: 'x3', s4: 'x4', s5: null });
  });

  it('has no take to play without a motion take', () => {
    expect(
      sessionFromTakes('', 'legs', [{ recordingId: 'a', role: 'range_sweep' }]).active_take,
    ).toBeNull();
  });

  it('guesses the role from the README’s file names', () => {
    expect(guessRole('sweep.wav')).toBe('range_sweep');
    expect(guessRole('legs-cal.wav')).toBe('mounting_calibration');
    expect(guessRole('arms-calibration.wav')).toBe('mounting_calibration');
    expect(guessRole('walk.wav')).toBe('motion');
    expect(guessRole('wave.wav')).toBe('motion');
    expect(guessRole('recording.wav')).toBe('motion');
    expect(guessRole('local.wav')).toBe('motion');
  });
});
