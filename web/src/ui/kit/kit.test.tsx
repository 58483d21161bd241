import { readFileSync } from 'node:fs';
import { renderToStaticMarkup } from 'react-dom/server';
import { describe, expect, it } from 'vitest';
import {
  Button,
  Checkbox,
  FileInput,
  Input,
  Panel,
  SegmentedControl,
  Select,
  StatusLine,
  nextIndex,
} from './kit';

// node has no DOM: the markup says the roles and names; kit.css says the sizes
const css = readFileSync(new URL('./kit.css', import.meta.url), 'utf8');

describe('kit', () => {
  it('buttons are real buttons (type=button), toggles announce their state', () => {
    const html = renderToStaticMarkup(
      <>
        <Button>Play</Button>
        <Button pressed>Follow</Button>
      </>,
    );
    expect(html).toContain(
      '<button type="button" class="kit-button kit-button--secondary">Play</button>',
    );
    expect(html).toMatch(/aria-pressed="true"[^>]*>Follow</);
  });

  it('fields are labelled: the label points at its control, a hidden label still names it', () => {
    const html = renderToStaticMarkup(
      <>
        <Input label="Your name" id="n" hint="optional" />
        <Select label="Take" hideLabel id="t" options={[{ value: 'a', label: 'first' }]} />
      </>,
    );
    expect(html).toContain('<label for="n"');
    expect(html).toContain('id="n" class="kit-input" aria-describedby="n-hint"');
    expect(html).toMatch(/<label for="t" class="[^"]*kit-visually-hidden">Take<\/label>/);
  });

  it('a segmented control is a named radio group, one option in the tab order', () => {
    const html = renderToStaticMarkup(
      <SegmentedControl
        label="Speed"
        value={1}
        onChange={() => undefined}
        options={[
          { value: 0.5, label: '½×' },
          { value: 1, label: '1×' },
          { value: 2, label: '2×' },
        ]}
      />,
    );
    expect(html).toContain('role="radiogroup" aria-label="Speed"');
    expect(html.match(/role="radio"/g)).toHaveLength(3);
    expect(html.match(/aria-checked="true"/g)).toHaveLength(1);
    expect(html).toMatch(/aria-checked="true" tabindex="0"[^>]*>1×/);
    expect(html.match(/tabindex="-1"/g)).toHaveLength(2);
    expect(nextIndex('ArrowRight', 2, 3)).toBe(0);
    expect(nextIndex('ArrowLeft', 0, 3)).toBe(2);
    expect(nextIndex('End', 0, 3)).toBe(2);
    expect(nextIndex('a', 0, 3)).toBeNull();
  });

  it('a panel is a section named by its heading; a problem is an alert, else a status', () => {
    const panel = renderToStaticMarkup(<Panel title="Comments">x</Panel>);
    const id = /aria-labelledby="([^"]+)"/.exec(panel)?.[1];
    expect(id).toBeTruthy();
    expect(panel).toContain(`<h3 id="${id}"`);
    expect(renderToStaticMarkup(<StatusLine>Saved</StatusLine>)).toContain('role="status"');
    expect(renderToStaticMarkup(<StatusLine tone="problem">No</StatusLine>)).toContain(
      'role="alert"',
    );
  });

  it('a checkbox and a file chooser are named by their labels, the chooser drawn as a button', () => {
    const html = renderToStaticMarkup(
      <>
        <Checkbox label="beside the take" checked readOnly />
        <FileInput label="Import a clip…" aria-label="import a clip" accept=".bvh" />
      </>,
    );
    expect(html).toMatch(/<label class="kit-check"><input type="checkbox"[^>]*\/><span>beside/);
    expect(html).toMatch(
      /<label class="kit-button kit-button--secondary kit-file"><input type="file" class="kit-visually-hidden" aria-label="import a clip" accept=".bvh"\/>Import a clip…<\/label>/,
    );
  });

  it('a file chooser can be the main action, and disabled: its input is, and it looks it', () => {
    const html = renderToStaticMarkup(
      <>
        <FileInput
          label="Upload a WAV here"
          variant="primary"
          aria-label="Upload a WAV here (into this session)"
          disabled
        />
        <FileInput label="Choose files…" variant="primary" multiple />
      </>,
    );
    expect(html).toContain(
      '<label class="kit-button kit-button--primary kit-file" aria-disabled="true">' +
        '<input type="file" class="kit-visually-hidden" disabled="" aria-label="Upload a WAV here (into this session)"/>' +
        'Upload a WAV here</label>',
    );
    // enabled: no disabled attribute at all (aria-disabled="false" would still read as a state)
    expect(html).toContain(
      '<label class="kit-button kit-button--primary kit-file"><input type="file" class="kit-visually-hidden" multiple=""/>Choose files…</label>',
    );
    const dimmed = css.slice(css.indexOf(".kit-file[aria-disabled='true'] {"));
    expect(dimmed.slice(0, dimmed.indexOf('}'))).toContain('opacity: 0.5');
  });

  it('targets are at least 44 px and focus is visible', () => {
    expect(css).toContain('--kit-target: 44px');
    for (const sel of ['.kit-button {', '.kit-input {', '.kit-check {']) {
      const rule = css.slice(css.indexOf(sel), css.indexOf('}', css.indexOf(sel)));
      expect(rule).toContain('min-height: var(--kit-target)');
    }
    expect(css).toMatch(/\.kit-button:focus-visible[\s\S]*box-shadow: var\(--kit-focus\)/);
  });
});
