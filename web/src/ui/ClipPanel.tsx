/**
 * Imported clips (keyframed BVH or glTF animation) of a session: import a file (POST
 * /api/s/{token}/clips; the server keeps its keys), play one in the viewport instead of the take
 * on the same timeline (through its time map once retiming made one), map its joints to the
 * session's bones where the names did not match, export it again, delete it.
 */
import { useEffect, useState } from 'react';
import type { components } from '../api/schema';
import { clipBoneQuats, type ClipPose } from '../mocap/clipPose';
import type { Clip, SessionDoc } from '../session/document';
import { exportUrl } from './ExportPanel';
import { Button, Checkbox, FileInput, Select } from './kit/kit';

export type { Clip };
type ClipKeysPublic = components['schemas']['ClipKeysPublic'];

/** What the player needs to pose the rig from a clip (SessionPlayer.clip). */
export interface ClipPlayback extends ClipPose {
  id: string;
}

export function clipsOf(doc: SessionDoc): Clip[] {
  return doc.clips;
}

async function detail(r: Response): Promise<string> {
  try {
    const body = (await r.json()) as { detail?: unknown };
    if (typeof body.detail === 'string') return body.detail;
  } catch {
    /* not JSON */
  }
  return `${r.status} ${r.statusText}`;
}

/**
 * The clip's retiming is dtw but its saved time map is the linear stand-in the page saves while
 * dtw aligns (session/retiming.ts withRetiming): the clip plays through that stand-in (said
 * beside it, until the dtw map replaces it and playback follows the new map), and the server
 * refuses to export it (409), so the links wait until the dtw map is saved (the server's twin:
 * clips/timemap.py dtw_pending).
 */
export function dtwAligning(doc: SessionDoc, clip: Clip): boolean {
  const tm = clip.time_map;
  const dtw = doc.retiming.some(
    (r) => r.clip === clip.id && r.method === 'dtw' && (!tm || r.take === tm.take),
  );
  return dtw && tm?.method !== 'dtw';
}

export function ClipPanel({
  token,
  doc,
  editable,
  bones,
  onChange,
  onReload,
  onPlay,
}: {
  token: string;
  doc: SessionDoc;
  editable: boolean;
  bones: readonly string[];
  onChange: (doc: SessionDoc) => void;
  /** The server changed the document (a clip added or removed): load it again. */
  onReload: () => Promise<void> | void;
  onPlay: (playback: ClipPlayback | null) => void;
}) {
  const clips = clipsOf(doc);
  const [message, setMessage] = useState('');
  const [playing, setPlaying] = useState<string | null>(null);
  const [beside, setBeside] = useState(false);
  const [keys, setKeys] = useState<ClipKeysPublic | null>(null);
  const base = `/api/s/${encodeURIComponent(token)}/clips`;
  const current = clips.find((c) => c.id === playing) ?? null;

  // the playing clip's poses follow its bone map (edited below)
  useEffect(() => {
    if (!current || !keys || keys.clip.id !== current.id) {
      onPlay(null);
      return;
    }
    const { frames, quat } = clipBoneQuats(
      {
        fps: current.fps,
        joints: keys.clip.joints,
        restDirM: keys.rest_dir_m.flat(),
        quatXyzw: keys.quat_xyzw,
      },
      current.bone_map,
      bones,
    );
    onPlay({
      id: current.id,
      fps: current.fps,
      frames,
      quat,
      timeMap: current.time_map ?? null,
      beside,
    });
  }, [current, keys, bones, onPlay, beside]);

  const importFile = async (file: File) => {
    setMessage(`Importing ${file.name}…`);
    const r = await fetch(`${base}?name=${encodeURIComponent(file.name)}`, {
      method: 'POST',
      headers: { 'Content-Type': 'application/octet-stream' },
      body: file,
    });
    if (!r.ok) {
      setMessage(`Not imported: ${await detail(r)}`);
      return;
    }
    const { clip } = (await r.json()) as { clip: Clip };
    const mapped = Object.keys(clip.bone_map).length;
    setMessage(
      `Imported ${clip.name}: ${clip.frames} frames at ${clip.fps} fps; ${mapped} of ` +
        `${bones.length} bones matched by name.`,
    );
    await onReload();
  };

  const play = async (clip: Clip) => {
    if (playing === clip.id) {
      setPlaying(null);
      return;
    }
    const r = await fetch(`${base}/${encodeURIComponent(clip.id)}`);
    if (!r.ok) {
      setMessage(`Cannot play ${clip.name}: ${await detail(r)}`);
      return;
    }
    setKeys((await r.json()) as ClipKeysPublic);
    setPlaying(clip.id);
  };

  const remove = async (clip: Clip) => {
    const r = await fetch(`${base}/${encodeURIComponent(clip.id)}`, { method: 'DELETE' });
    if (!r.ok) {
      setMessage(`Not deleted: ${await detail(r)}`);
      return;
    }
    if (playing === clip.id) setPlaying(null);
    await onReload();
  };

  /** bone ← joint (the UI's direction); the document keeps joint → bone. */
  const setJoint = (clip: Clip, bone: string, joint: string) => {
    const map: Record<string, string> = {};
    for (const [j, b] of Object.entries(clip.bone_map)) if (b !== bone && j !== joint) map[j] = b;
    if (joint) map[joint] = bone;
    onChange({
      ...doc,
      clips: clips.map((c) => (c.id === clip.id ? { ...c, bone_map: map } : c)),
    });
  };

  return (
    <div className="panel" data-testid="clip-panel">
      <h3>Animation clips</h3>
      <p>Keyframed animation (BVH, glTF/GLB) to compare with the take, on the same timeline.</p>
      {editable && (
        <FileInput
          label="Import a clip…"
          accept=".bvh,.glb,.gltf"
          aria-label="import a clip"
          onChange={(e) => {
            const file = e.target.files?.[0];
            e.target.value = '';
            if (file) void importFile(file);
          }}
        />
      )}
      {message && (
        <p role="status" data-testid="clip-status">
          {message}
        </p>
      )}
      {clips.map((clip) => {
        const boneToJoint = Object.fromEntries(
          Object.entries(clip.bone_map).map(([j, b]) => [b, j]),
        );
        const aligning = dtwAligning(doc, clip);
        return (
          <div key={clip.id} data-clip={clip.name}>
            <div className="joint">
              <span className="joint__name">{clip.name}</span>
              <span>
                {clip.frames} frames, {clip.fps} fps{clip.time_map ? ', retimed' : ''}
              </span>
              <Button onClick={() => void play(clip)}>
                {playing === clip.id ? 'Show the take' : 'Play in the view'}
              </Button>
              {aligning && (
                <span role="status" data-testid="clip-stand-in">
                  {'Until dtw’s map arrives, this clip plays on the linear stand-in through ' +
                    'the pairs, and export waits for it.'}
                </span>
              )}
              {(['bvh', 'glb', 'csv'] as const).map((format) =>
                aligning ? (
                  <span key={format} className="clip__export--waiting" aria-disabled="true">
                    {format.toUpperCase()}
                  </span>
                ) : (
                  <a
                    key={format}
                    aria-label={`export ${clip.name || clip.id} as ${format.toUpperCase()}${clip.time_map ? ", retimed on the take's clock" : ''}`}
                    href={exportUrl(token, {
                      format,
                      fps: clip.fps,
                      units: 'm',
                      startS: null,
                      endS: null,
                      take: null,
                      clip: clip.id,
                    })}
                  >
                    {format.toUpperCase()}
                  </a>
                ),
              )}
              {editable && (
                <Button variant="danger" onClick={() => void remove(clip)}>
                  Delete
                </Button>
              )}
            </div>
            {playing === clip.id && (
              <Checkbox
                className="joint"
                label="beside the take (green), not instead of it"
                checked={beside}
                onChange={(e) => setBeside(e.target.checked)}
              />
            )}
            {playing === clip.id &&
              bones.map((bone) => (
                <div className="joint" key={bone}>
                  <span className="joint__name">{bone.replaceAll('_', ' ')}</span>
                  <Select
                    label={`clip joint for ${bone}`}
                    hideLabel
                    disabled={!editable}
                    value={boneToJoint[bone] ?? ''}
                    onChange={(e) => setJoint(clip, bone, e.target.value)}
                    options={[
                      { value: '', label: '— rest pose —' },
                      ...clip.joints.map((j) => ({ value: j, label: j })),
                    ]}
                  />
                </div>
              ))}
          </div>
        );
      })}
    </div>
  );
}
