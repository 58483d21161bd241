/**
 * Label in name (WCAG 2.5.3): a file chooser's accessible name starts with the words it shows,
 * so "click Upload a WAV here" (a voice user says what they see) finds it. The pages' own
 * markup, rendered as the server would (node has no DOM).
 */
import { renderToStaticMarkup } from 'react-dom/server';
import { MemoryRouter } from 'react-router-dom';
import { describe, expect, it } from 'vitest';
import { emptyDocument } from '../session/document';
import { TakesPanel } from './TakesPanel';
import { UploadPage } from './UploadPage';

/** Each file chooser's visible text and accessible name (its aria-label, else that text). */
function fileChoosers(html: string): { shown: string; name: string }[] {
  const found = [
    ...html.matchAll(/<label class="[^"]*kit-file[^"]*"[^>]*>(<input [^>]*>)([^<]*)</g),
  ];
  return found.map(([, input, shown]) => ({
    shown: shown as string,
    name: /aria-label="([^"]*)"/.exec(input as string)?.[1] ?? (shown as string),
  }));
}

describe('a file chooser is named by what it shows', () => {
  it('the Takes panel and /upload', () => {
    const html = renderToStaticMarkup(
      <MemoryRouter>
        <TakesPanel
          token="t"
          doc={emptyDocument('x')}
          names={{}}
          playing={null}
          onChange={() => undefined}
          onPlay={() => undefined}
        />
        <UploadPage />
      </MemoryRouter>,
    );
    const choosers = fileChoosers(html);
    expect(choosers.map((c) => c.shown)).toEqual(['Upload a WAV here', 'Choose files…']);
    for (const { shown, name } of choosers) expect(name.startsWith(shown)).toBe(true);
    expect(choosers.map((c) => c.name)).toEqual([
      'Upload a WAV here (into this session)',
      'Choose files… (WAV recordings to upload)',
    ]);
  });
});
