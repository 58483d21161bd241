/**
 * The calibration wizard's skeleton: the template, the root, each bone's length and its sensor
 * (wiggle a limb: the sensor that moves is offered). Edits go to the document through onChange.
 */
import { groundContactOn, hasLegs } from '../mocap/ground';
import {
  POSITIONS,
  TEMPLATES,
  type Position,
  type Rig,
  type RigBone,
  type SessionDoc,
} from '../session/document';
import { Button, Checkbox } from './kit/kit';

export function SkeletonPanel({
  doc,
  moving,
  listening = true,
  onChange,
}: {
  doc: SessionDoc & { rig: Rig };
  moving: number; // the position (0..4) that moves now, −1: none
  /** Frames are coming in (1. Frames from is started): wiggling can name a sensor. */
  listening?: boolean;
  onChange: (doc: SessionDoc) => void;
}) {
  const change = onChange;
  const rig = doc.rig;
  const setRig = (next: Rig) => change({ ...doc, rig: next });
  const setBone = (i: number, patch: Partial<RigBone>) =>
    setRig({ ...rig, bones: rig.bones.map((b, k) => (k === i ? { ...b, ...patch } : b)) });
  return (
    <div className="panel">
      <h3>2. Skeleton</h3>
      <label>
        Template{' '}
        <select
          className="kit-input kit-select"
          value={rig.template in TEMPLATES ? rig.template : ''}
          onChange={(e) => {
            const t = TEMPLATES[e.target.value];
            if (t) setRig(structuredClone(t.rig));
          }}
        >
          {!(rig.template in TEMPLATES) && <option value="">{rig.template}</option>}
          {Object.entries(TEMPLATES).map(([k, t]) => (
            <option key={k} value={k}>
              {t.label}
            </option>
          ))}
        </select>
      </label>
      <label>
        Root (m){' '}
        {[0, 1, 2].map((a) => (
          <input
            className="kit-input"
            key={a}
            type="number"
            step={0.05}
            aria-label={`root ${'xyz'[a]}`}
            value={rig.root_m[a]}
            onChange={(e) => {
              const r = [...rig.root_m] as [number, number, number];
              r[a] = Number(e.target.value);
              setRig({ ...rig, root_m: r });
            }}
          />
        ))}
      </label>
      <Checkbox
        title="Accelerometers measure each bone's direction, not where the body is: with this on, the root's height is whatever puts the lowest foot (or hand) on the ground in every frame"
        checked={groundContactOn(
          doc.ground_contact,
          rig.bones.map((b) => b.name),
        )}
        onChange={(e) => change({ ...doc, ground_contact: e.target.checked })}
        label={`Feet on the ground (the lowest joint touches it${
          hasLegs(rig.bones.map((b) => b.name))
            ? '; on by default with legs'
            : '; off by default without legs'
        })`}
      />
      <p className="muted small" data-testid="assign-hint">
        {!listening
          ? 'Which sensor is on which bone: choose it beside the bone, or press Start under 1. and wiggle one limb at a time: the sensor that moves is offered.'
          : moving < 0
            ? 'Wiggle one limb at a time: the sensor that moves is offered beside its bone.'
            : `${POSITIONS[moving]} moves: press “Use the moving one” beside the bone it is on.`}
      </p>
      {rig.bones.map((b, i) => {
        const pos = doc.sensor_assignment[b.name]?.position;
        const isMoving = moving >= 0 && POSITIONS[moving] === pos;
        return (
          <div
            className="joint"
            key={b.name}
            data-bone={b.name}
            style={isMoving ? { outline: '2px solid #ffd60a' } : undefined}
          >
            <span className="joint__name">{b.name.replaceAll('_', ' ')}</span>
            <label>
              <input
                className="kit-input"
                type="number"
                step={1}
                aria-label={`length of ${b.name} in cm`}
                value={Math.round(b.length_m * 100)}
                onChange={(e) => setBone(i, { length_m: Number(e.target.value) / 100 })}
              />{' '}
              cm
            </label>
            <select
              className="kit-input kit-select"
              aria-label={`sensor of ${b.name}`}
              value={pos ?? ''}
              onChange={(e) => {
                const assignment = { ...doc.sensor_assignment };
                if (e.target.value) assignment[b.name] = { position: e.target.value as Position };
                else delete assignment[b.name];
                change({ ...doc, sensor_assignment: assignment });
              }}
            >
              <option value="">no sensor</option>
              {POSITIONS.map((p) => (
                <option key={p} value={p}>
                  {p}
                </option>
              ))}
            </select>
            <Button
              disabled={moving < 0}
              onClick={() =>
                change({
                  ...doc,
                  sensor_assignment: {
                    ...doc.sensor_assignment,
                    [b.name]: { position: POSITIONS[moving] as Position },
                  },
                })
              }
            >
              {moving >= 0 ? `Use the moving one (${POSITIONS[moving]})` : 'Wiggle this limb…'}
            </Button>
          </div>
        );
      })}
    </div>
  );
}
