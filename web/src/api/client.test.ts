import { describe, expect, it } from 'vitest';
import { apiErrorText, recordingUrl } from './client';
import { describeProgress } from './recordingEvents';
import { setWorkspace } from './workspace';

describe('API errors and progress, in words', () => {
  it("gives the server's own detail, or why there was no answer", () => {
    expect(apiErrorText({ detail: 'no recording "x": it may have been deleted' })).toBe(
      'no recording "x": it may have been deleted',
    );
    expect(apiErrorText(undefined, new Response(null, { status: 502 }))).toBe(
      'the server answered HTTP 502',
    );
    expect(apiErrorText(new TypeError('Failed to fetch'))).toBe(
      'the server is unreachable: is `accmocap serve` running?',
    );
  });

  it('says where a decode is', () => {
    expect(describeProgress({ status: 'queued', progress: 0, error: null })).toBe(
      'queued for decoding',
    );
    expect(describeProgress({ status: 'decoding', progress: 0.423, error: null })).toBe(
      'decoding 42 %',
    );
    expect(describeProgress({ status: 'done', progress: 1, error: null })).toBe('decoded');
    expect(
      describeProgress({
        status: 'failed',
        progress: 0.1,
        error: 'no sync signal on either channel',
      }),
    ).toBe('decoding failed: no sync signal on either channel');
  });

  it('names recording resources safely, in the current workspace', () => {
    setWorkspace('tok_en-1');
    expect(recordingUrl('ab/c', 'frames.csv')).toBe('/api/w/tok_en-1/recordings/ab%2Fc/frames.csv');
  });
});
