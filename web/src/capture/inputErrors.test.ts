import { describe, expect, it } from 'vitest';
import { captureUnsupported, describeInputError } from './inputErrors';

const domError = (name: string) => Object.assign(new Error('x'), { name });

describe('input errors a person can act on', () => {
  it('says how to allow the microphone when permission is denied', () => {
    expect(describeInputError(domError('NotAllowedError'))).toMatch(
      /allow the microphone.*Start capture again/,
    );
  });

  it('says to plug the board in when there is no input device', () => {
    expect(describeInputError(domError('NotFoundError'))).toMatch(
      /^no audio input device was found: plug the board/,
    );
  });

  it('names a busy input and a vanished one', () => {
    expect(describeInputError(domError('NotReadableError'))).toMatch(
      /another program may be using it/,
    );
    expect(describeInputError(domError('OverconstrainedError'))).toMatch(/pick another one/);
  });

  it('keeps the message of anything else', () => {
    expect(describeInputError(new Error('boom'))).toBe(
      'the audio input could not be started (boom)',
    );
    expect(describeInputError({ name: 'SecurityError' })).toMatch(/https or on localhost/);
  });

  it('explains why a browser cannot capture at all', () => {
    const ok = { isSecureContext: true, hasMediaDevices: true, hasAudioWorklet: true };
    expect(captureUnsupported(ok)).toBeNull();
    expect(captureUnsupported({ ...ok, isSecureContext: false })).toMatch(/https or on localhost/);
    expect(captureUnsupported({ ...ok, hasAudioWorklet: false })).toMatch(/no AudioWorklet/);
  });
});
