/**
 * The twist about the vertical per joint (DESIGN.md section 2, item 3): its keys, and the
 * angle at the current time, typed on edit links (it needs no 3D view), shown on view links.
 */
import type { SessionDoc } from '../session/document';
import { Button, Input } from './kit/kit';

const DEG = 180 / Math.PI;

export function TwistPanel({
  names,
  doc,
  twistRad,
  editable,
  onTwistDeg,
  onClear,
}: {
  names: readonly string[]; // the rig's bones
  doc: SessionDoc;
  twistRad: readonly number[]; // per bone, at the current time
  editable: boolean;
  onTwistDeg: (bone: string, deg: number) => void; // key this twist at the current time
  onClear: (bone: string) => void; // remove the bone's keys
}) {
  return (
    <>
      <h3>Twist about the vertical</h3>
      <p>
        {editable
          ? 'Drag a green ring in the view (or type an angle) to key the twist at the current time.'
          : 'Twist keys of this session.'}
      </p>
      {names.map((name, b) => {
        const keys = doc.twist_keys.filter((k) => k.bone === name).length;
        const deg = Math.round((twistRad[b] ?? 0) * DEG);
        return (
          <div className="joint" key={name} data-joint={name}>
            <span className="joint__name">{name.replaceAll('_', ' ')}</span>
            <span data-testid={`keys-${name}`}>
              {keys} {keys === 1 ? 'key' : 'keys'}
            </span>
            {editable ? (
              <span className="joint__angle">
                <Input
                  label={`twist of ${name} in degrees`}
                  hideLabel
                  className="joint__field"
                  type="number"
                  step={5}
                  inputMode="decimal"
                  value={deg}
                  onChange={(e) => onTwistDeg(name, Number(e.target.value))}
                />
                <span aria-hidden="true">°</span>
              </span>
            ) : (
              <span data-testid={`twist-${name}`}>{deg}°</span>
            )}
            {editable && keys > 0 && (
              <Button variant="quiet" onClick={() => onClear(name)}>
                Clear keys
              </Button>
            )}
          </div>
        );
      })}
    </>
  );
}
