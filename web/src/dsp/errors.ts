/**
 * Errors of the decoder, worded for the person holding the cable: the same sentences as the
 * Python DecodeError messages (server/accmocap/decode/analysis.py), so the live page and the
 * batch report say the same thing about the same recording.
 */

/** What kind of trouble, for the status line's state. */
export type DecodeTrouble = 'no-signal' | 'no-sync' | 'weak' | 'uncertain';

export class DecodeError extends Error {
  constructor(
    message: string,
    readonly trouble: DecodeTrouble,
  ) {
    super(message);
    this.name = 'DecodeError';
  }
}

export const MESSAGES = Object.freeze({
  silent:
    'the recording is silent on both channels: is the board switched on and plugged ' +
    'into the line-in (not the microphone input)?',
  noSync: 'no sync signal on either channel: is the right-channel cable connected?',
  noData:
    "the sync is there but the multiplexer's channel is silent: is the left-channel " +
    'cable connected?',
  weakSync: 'the sync signal is too weak to lock on: turn the line-in gain up or check the cable',
  irregular: (cycles: number, seconds: number): string =>
    `found only ${cycles} regular sync cycles in the first ${seconds.toFixed(0)} s: the sync ` +
    'is too irregular to lock on (a noisy cable, or a recorder that drops samples?)',
  wrongRate: (cycleHz: number, nominalHz: number): string =>
    `the sync runs at ${cycleHz.toFixed(1)} Hz, far from the board's ${nominalHz.toFixed(0)} Hz: ` +
    "is the file's sample rate right?",
  tooShort: (seconds: number): string =>
    `the recording is only ${seconds.toFixed(2)} s long: too short to decode ` +
    '(record at least a second)',
  stillStart:
    "could not tell which sync edge starts the cycle (nothing moved and the sensors' noise does " +
    "not stand out): move a limb for a second at the start of the take, or give the board's " +
    'profile with --board',
  stillStartWithBoard:
    'could not tell which sync edge starts the cycle, not even with the board profile (nothing ' +
    'moved): move a limb for a second at the start of the take, and check the profile is this ' +
    "board's",
  noCycle:
    'found the sync signal but no complete cycle: is the recording long enough ' +
    '(at least a second)?',
});
