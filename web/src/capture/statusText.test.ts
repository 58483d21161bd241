import { describe, expect, it } from 'vitest';
import type { DemuxStatus } from '../dsp/demux';
import { formatRate, formatStatus } from './statusText';

function status(patch: Partial<DemuxStatus>): DemuxStatus {
  return {
    state: 'locked',
    message: '',
    sampleRateHz: 44100,
    cycleHz: 59.71,
    swappedChannels: false,
    syncPolarity: 'normal',
    dataPolarity: 'normal',
    dataPolarityFrom: 'sync polarity',
    startEdge: 'motion',
    coupling: null,
    ringingCorrected: false,
    frames: 120,
    gaps: 0,
    ...patch,
  };
}

describe('the live monitor line', () => {
  it('reads "Locked · 59.7 Hz · 44.1 kHz · 2 channels" when locked', () => {
    expect(formatStatus(status({}), 2, 'stereo')).toEqual({
      tone: 'ok',
      text: 'Locked · 59.7 Hz · 44.1 kHz · 2 channels',
    });
  });

  it('says when it corrected swapped channels', () => {
    expect(formatStatus(status({ swappedChannels: true }), 2, 'stereo').text).toBe(
      'Locked · 59.7 Hz · 44.1 kHz · 2 channels · channels swapped (corrected)',
    );
  });

  it("puts the demultiplexer's own words after what is wrong", () => {
    const line = formatStatus(
      status({
        state: 'no-sync',
        cycleHz: null,
        message: 'no sync signal on either channel: is the right-channel cable connected?',
      }),
      2,
      'stereo',
    );
    expect(line.tone).toBe('problem');
    expect(line.text).toBe(
      'No sync · 44.1 kHz · 2 channels · no sync signal on either channel: is the right-channel cable connected?',
    );
    expect(formatStatus(status({ state: 'no-signal', message: '' }), 2, 'unknown').text).toBe(
      'No signal · 44.1 kHz · 2 channels',
    );
    expect(
      formatStatus(status({ state: 'clipping', message: 'lower the input gain' }), 2, 'stereo')
        .text,
    ).toMatch(/^Clipping · .* · lower the input gain$/);
  });

  it('waits without alarm while analysing', () => {
    const line = formatStatus(
      status({ state: 'analysing', cycleHz: null, message: 'measuring the cycle' }),
      2,
      'stereo',
    );
    expect(line).toEqual({
      tone: 'waiting',
      text: 'Analysing · 44.1 kHz · 2 channels · measuring the cycle',
    });
  });

  it('does not say the same thing twice', () => {
    const line = formatStatus(
      status({ state: 'waiting', cycleHz: null, message: 'waiting for audio' }),
      2,
      'unknown',
    );
    expect(line).toEqual({ tone: 'waiting', text: 'Waiting for audio · 44.1 kHz · 2 channels' });
  });

  it('puts a mono input before anything the demultiplexer says', () => {
    const line = formatStatus(status({}), 2, 'mono');
    expect(line.tone).toBe('problem');
    expect(line.text).toBe(
      'Mono input · 44.1 kHz · this browser gave a mono input: pick the line-in and make sure it is set to stereo',
    );
    expect(formatStatus(status({}), 1, 'unknown').text).toMatch(/^Mono input/);
  });

  it('formats sample rates the way people say them', () => {
    expect(formatRate(44100)).toBe('44.1 kHz');
    expect(formatRate(48000)).toBe('48 kHz');
    expect(formatRate(22050)).toBe('22.05 kHz');
    expect(formatRate(8000)).toBe('8 kHz');
  });

  it('says to move a limb while the start edge is still uncertain, as a wait, not a fault', () => {
    const line = formatStatus(
      status({ state: 'uncertain', message: 'could not tell which sync edge starts the cycle' }),
      2,
      'stereo',
    );
    expect(line.tone).toBe('waiting');
    expect(line.text).toBe(
      'Move a limb to lock · 44.1 kHz · 2 channels · the start edge is still uncertain',
    );
  });
});
