/**
 * getUserMedia's and AudioContext's failures, as sentences a person can act on (issue 5,
 * item 2). Pure: takes the DOMException's name, so it is tested without a browser.
 */

export function describeInputError(error: unknown): string {
  const name = error instanceof Error || isNamed(error) ? (error as { name: string }).name : '';
  switch (name) {
    case 'NotAllowedError':
    case 'PermissionDeniedError':
      return (
        'the browser was not allowed to use the audio input: allow the microphone for this ' +
        'site (the icon at the left of the address bar) and press Start capture again'
      );
    case 'NotFoundError':
    case 'DevicesNotFoundError':
      return (
        'no audio input device was found: plug the board into the line-in (or a USB sound ' +
        'card), then press Start capture again'
      );
    case 'NotReadableError':
    case 'TrackStartError':
      return (
        'the audio input could not be opened: another program may be using it, or the ' +
        'system blocked it; close it and try again'
      );
    case 'OverconstrainedError':
      return 'the chosen input is not available any more: pick another one in the list';
    case 'SecurityError':
      return 'audio input needs a secure page: open the app over https or on localhost';
    case 'AbortError':
      return 'the audio input stopped while opening: try again';
    default: {
      const message = error instanceof Error ? error.message : String(error);
      return `the audio input could not be started (${message || 'unknown error'})`;
    }
  }
}

function isNamed(x: unknown): x is { name: string } {
  return typeof x === 'object' && x !== null && typeof (x as { name?: unknown }).name === 'string';
}

/** Why this browser cannot capture at all, or null when it can. */
export function captureUnsupported(env: {
  isSecureContext: boolean;
  hasMediaDevices: boolean;
  hasAudioWorklet: boolean;
}): string | null {
  if (!env.isSecureContext) {
    return 'audio input needs a secure page: open the app over https or on localhost';
  }
  if (!env.hasMediaDevices) return 'this browser cannot open audio inputs (no mediaDevices)';
  if (!env.hasAudioWorklet) {
    return 'this browser has no AudioWorklet: use a current Chromium, Firefox or Safari';
  }
  return null;
}
