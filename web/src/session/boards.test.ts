import { describe, expect, it } from 'vitest';
import type { BoardPublic, RecordingPublic } from '../api/client';
import {
  boardSummary,
  boardSweeps,
  currentBoardId,
  forgetLegacySerials,
  groupSweeps,
  legacySerials,
  sensorsFromForm,
  setCurrentBoardId,
} from './boards';

function memory() {
  const m = new Map<string, string>();
  return {
    getItem: (k: string) => m.get(k) ?? null,
    setItem: (k: string, v: string) => void m.set(k, v),
    removeItem: (k: string) => void m.delete(k),
  };
}

const SERIALS = { s1: 'A1', s2: 'A2', s3: 'A3', s4: 'A4', s5: 'A5' };
const NONE = { s1: null, s2: null, s3: null, s4: null, s5: null };

function board(over: Partial<BoardPublic> = {}): BoardPublic {
  return {
    id: 'b'.repeat(32),
    name: 'Blue',
    created_at: '2026-12-16T10:00:00Z',
    updated_at: '2026-12-16T10:00:00Z',
    sensors: SERIALS,
    profile_id: null,
    profile: null,
    positions: (['s1', 's2', 's3', 's4', 's5'] as const).map((p, k) => ({
      position: p,
      serial: SERIALS[p],
      range_calibration_id: k < 2 ? k + 1 : null,
      calibrated_at: k < 2 ? '2026-12-16T10:00:00Z' : null,
    })),
    recordings: 0,
    ...over,
  };
}

function rec(id: string, over: Partial<RecordingPublic> = {}): RecordingPublic {
  return {
    id,
    name: id,
    sensors: NONE,
    board_id: null,
    created_at: '2026-12-16T10:00:00Z',
    size_bytes: 1,
    sample_rate_hz: 48000,
    channels: 2,
    audio_frames: 1,
    audio_format: 'WAV',
    audio_subtype: 'PCM_16',
    duration_s: 1,
    status: 'done',
    progress: 1,
    error: null,
    attempts: 1,
    frame_count: 10,
    report: null,
    ...over,
  };
}

describe('boards in the browser', () => {
  it('remember the chosen board, and offer serials from before boards exactly once', () => {
    const store = memory();
    expect(currentBoardId(store)).toBeNull();
    setCurrentBoardId('x'.repeat(32), store);
    expect(currentBoardId(store)).toBe('x'.repeat(32));
    setCurrentBoardId(null, store);
    expect(currentBoardId(store)).toBeNull();

    expect(legacySerials(store)).toBeNull();
    // what older versions wrote (boardSerials.ts)
    store.setItem('accmocap.board.serials', JSON.stringify({ s1: 'old1', s3: 'old3' }));
    expect(legacySerials(store)).toEqual({ s1: 'old1', s3: 'old3' });
    forgetLegacySerials(store);
    expect(legacySerials(store)).toBeNull();
  });

  it('say what a board knows in one line, and send blank serials as none', () => {
    expect(boardSummary(board())).toBe(
      's1 A1, s2 A2, s3 A3, s4 A4, s5 A5 · 2 of 5 range calibrated · no profile',
    );
    expect(boardSummary(board({ sensors: NONE }))).toMatch(/^no serials yet/);
    expect(sensorsFromForm({ s1: ' Z1 ', s2: '' })).toEqual({ ...NONE, s1: 'Z1' });
  });

  it('offer every decoded sweep of the board, the session’s own first', () => {
    const b = board();
    const recs = [
      rec('old', { board_id: b.id, created_at: '2026-12-15T10:00:00Z' }),
      rec('new', { board_id: b.id, created_at: '2026-12-16T11:00:00Z' }),
      rec('same-serials', { sensors: SERIALS, created_at: '2026-12-14T10:00:00Z' }),
      rec('other-board', { board_id: 'c'.repeat(32), sensors: SERIALS }),
      rec('partial', { sensors: { ...NONE, s1: 'A1' } }),
      rec('decoding', { board_id: b.id, status: 'decoding' }),
    ];
    // the same five sensors on another board entry are the same sensors: offered too
    expect(boardSweeps(recs, b).map((r) => r.id)).toEqual([
      'new',
      'other-board',
      'old',
      'same-serials',
    ]);
    expect(boardSweeps(recs, b, new Set(['same-serials'])).map((r) => r.id)[0]).toBe(
      'same-serials',
    );
  });

  it('put the sweeps first in the range step, every other take under them', () => {
    const choices = [
      { id: 'a', name: 'walk.wav' },
      { id: 'b', name: 'legs-cal.wav' },
      { id: 'c', name: 'Sweep, Tuesday' },
      { id: 'd', name: 'take 4' }, // a range sweep in this session, whatever its name
      { id: 'e', name: 'range.wav' },
    ];
    const { sweeps, others } = groupSweeps(choices, new Set(['d']));
    expect(sweeps.map((c) => c.id)).toEqual(['c', 'd', 'e']);
    expect(others.map((c) => c.id)).toEqual(['a', 'b']);
    expect(groupSweeps([], new Set()).sweeps).toEqual([]);
  });
});
