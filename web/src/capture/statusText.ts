/**
 * The live monitor's one line (issue 5, item 3): "Locked · 59.7 Hz · 44.1 kHz · 2 channels",
 * or what is wrong, in words a person can act on. Pure, so it is tested without a browser.
 */
import type { DemuxStatus } from '../dsp/demux';
import { MONO_MESSAGE, type ChannelVerdict } from './monoCheck';

export type StatusTone = 'ok' | 'waiting' | 'problem';

export interface StatusLine {
  tone: StatusTone;
  text: string;
}

const STATE_LABELS: Record<DemuxStatus['state'], string> = {
  waiting: 'Waiting for audio',
  analysing: 'Analysing',
  uncertain: 'Move a limb to lock',
  locked: 'Locked',
  'no-signal': 'No signal',
  'no-sync': 'No sync',
  weak: 'Weak signal',
  clipping: 'Clipping',
};

/** 44100 -> "44.1 kHz", 48000 -> "48 kHz", 22050 -> "22.05 kHz". */
export function formatRate(sampleRateHz: number): string {
  const khz = Math.round(sampleRateHz / 10) / 100;
  return `${khz} kHz`;
}

/** What the monitor says, from the demultiplexer's status and the channel check. */
export function formatStatus(
  status: DemuxStatus,
  channels: number,
  verdict: ChannelVerdict,
): StatusLine {
  const rate = formatRate(status.sampleRateHz);
  const channelText = `${channels} channel${channels === 1 ? '' : 's'}`;
  if (channels < 2 || verdict === 'mono') {
    return { tone: 'problem', text: `Mono input · ${rate} · ${MONO_MESSAGE}` };
  }
  const label = STATE_LABELS[status.state];
  if (status.state === 'locked') {
    const parts = [label];
    if (status.cycleHz !== null) parts.push(`${status.cycleHz.toFixed(1)} Hz`);
    parts.push(rate, channelText);
    if (status.swappedChannels) parts.push('channels swapped (corrected)');
    return { tone: 'ok', text: parts.join(' · ') };
  }
  if (status.state === 'uncertain') {
    // not a fault: the start edge is told once something moves (DESIGN.md section 1)
    return {
      tone: 'waiting',
      text: [label, rate, channelText, 'the start edge is still uncertain'].join(' · '),
    };
  }
  const tone: StatusTone =
    status.state === 'waiting' || status.state === 'analysing' ? 'waiting' : 'problem';
  const detail = status.message.trim();
  const says = detail && detail.toLowerCase() !== label.toLowerCase() ? [detail] : [];
  return { tone, text: [label, rate, channelText, ...says].join(' · ') };
}
