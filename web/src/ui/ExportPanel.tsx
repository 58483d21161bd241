/**
 * "Export": the take on screen as BVH, glTF binary or CSV, at a chosen rate, units and range,
 * downloaded from the server (GET /api/s/{token}/export.{fmt}), where the one solve behind the
 * API and `accmocap export` makes it (server/accmocap/export). A file that cannot be made gets
 * the server's one sentence, not a broken download.
 */
import { useState } from 'react';
import { Button, Input, Select, StatusLine } from './kit/kit';

export type ExportFormat = 'bvh' | 'glb' | 'csv';

export interface ExportRequest {
  format: ExportFormat;
  fps: number;
  units: 'm' | 'cm';
  startS: number | null; // s from the take's start; null: from the start
  endS: number | null; // null: to the end
  take: string | null; // recording id; null: the session's take
  clip?: string | null; // an imported clip instead of a take
}

export function exportUrl(token: string, r: ExportRequest): string {
  const q = new URLSearchParams({ fps: String(r.fps), units: r.units });
  if (r.clip) q.set('clip', r.clip);
  else if (r.take) q.set('take', r.take);
  if (r.startS !== null) q.set('start', String(r.startS));
  if (r.endS !== null) q.set('end', String(r.endS));
  return `/api/s/${encodeURIComponent(token)}/export.${r.format}?${q.toString()}`;
}

/** The file name the server gave (Content-Disposition), else a plain one. */
function filenameOf(r: Response, fallback: string): string {
  const cd = r.headers.get('Content-Disposition') ?? '';
  const star = /filename\*=utf-8''([^;]+)/i.exec(cd);
  if (star?.[1]) return decodeURIComponent(star[1]);
  const plain = /filename="([^"]+)"/i.exec(cd);
  return plain?.[1] ?? fallback;
}

export function ExportPanel({
  token,
  take,
  durationS,
}: {
  token: string;
  take: string | null;
  durationS: number;
}) {
  const [format, setFormat] = useState<ExportFormat>('bvh');
  const [fps, setFps] = useState(60);
  const [units, setUnits] = useState<'m' | 'cm'>('m');
  const [start, setStart] = useState('');
  const [end, setEnd] = useState('');
  const [state, setState] = useState<{ busy: boolean; message: string }>({
    busy: false,
    message: '',
  });

  const download = async () => {
    setState({ busy: true, message: 'Exporting…' });
    const url = exportUrl(token, {
      format,
      fps,
      units,
      startS: start === '' ? null : Number(start),
      endS: end === '' ? null : Number(end),
      take,
    });
    try {
      const r = await fetch(url);
      if (!r.ok) {
        let detail = `${r.status} ${r.statusText}`;
        try {
          const body = (await r.json()) as { detail?: unknown };
          if (typeof body.detail === 'string') detail = body.detail;
        } catch {
          /* not JSON */
        }
        setState({ busy: false, message: `Not exported: ${detail}` });
        return;
      }
      const blob = await r.blob();
      const name = filenameOf(r, `take.${format}`);
      const a = document.createElement('a');
      a.href = URL.createObjectURL(blob);
      a.download = name;
      document.body.append(a);
      a.click();
      a.remove();
      setTimeout(() => URL.revokeObjectURL(a.href), 10_000);
      setState({ busy: false, message: `Downloaded ${name} (${Math.round(blob.size / 1024)} kB)` });
    } catch (e) {
      setState({
        busy: false,
        message: `Not exported: ${e instanceof Error ? e.message : String(e)}`,
      });
    }
  };

  return (
    <div className="panel" data-testid="export-panel">
      <h3>Export</h3>
      <p>
        The take as the view shows it, on a humanoid skeleton (Hips, Spine, RightArm, …) for
        Blender, Maya or a game engine.
      </p>
      <div className="export-row">
        <Select
          label="Format"
          aria-label="export format"
          value={format}
          options={[
            { value: 'bvh', label: 'BVH' },
            { value: 'glb', label: 'glTF binary (GLB)' },
            { value: 'csv', label: 'CSV (positions, rotations)' },
          ]}
          onChange={(e) => setFormat(e.target.value as ExportFormat)}
        />
        <Select
          label="Rate"
          aria-label="export rate"
          value={String(fps)}
          options={[24, 25, 30, 50, 60, 120].map((r) => ({ value: String(r), label: `${r} fps` }))}
          onChange={(e) => setFps(Number(e.target.value))}
        />
        <Select
          label="Units"
          aria-label="export units"
          value={units}
          disabled={format === 'glb'}
          title={format === 'glb' ? 'glTF is always in metres' : undefined}
          options={[
            { value: 'm', label: 'metres' },
            { value: 'cm', label: 'centimetres' },
          ]}
          onChange={(e) => setUnits(e.target.value as 'm' | 'cm')}
        />
      </div>
      <div className="export-row">
        <Input
          label="From (s)"
          aria-label="export from (s)"
          type="number"
          min={0}
          step={0.1}
          placeholder="0"
          value={start}
          onChange={(e) => setStart(e.target.value)}
        />
        <Input
          label="To (s)"
          aria-label="export to (s)"
          type="number"
          min={0}
          step={0.1}
          placeholder={durationS.toFixed(1)}
          value={end}
          onChange={(e) => setEnd(e.target.value)}
        />
        <Button variant="primary" disabled={state.busy} onClick={() => void download()}>
          Export
        </Button>
      </div>
      {state.message && (
        <StatusLine
          data-testid="export-status"
          tone={state.busy ? 'busy' : state.message.startsWith('Not exported') ? 'problem' : 'ok'}
        >
          {state.message}
        </StatusLine>
      )}
    </div>
  );
}
