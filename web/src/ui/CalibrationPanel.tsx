/**
 * The session's sensor assignment and mounting calibrations, with their quality figures
 * (DESIGN.md section 2, item 2). Editing happens in the calibration wizard.
 */
import { Link, useParams } from 'react-router-dom';
import { MAX_ANGLE_ERROR_DEG } from '../mocap/mounting';
import type { SessionDoc } from '../session/document';

export function CalibrationPanel({ doc, editable }: { doc: SessionDoc; editable: boolean }) {
  const { token = '' } = useParams();
  const bones = doc.rig?.bones ?? [];
  return (
    <div className="panel" data-testid="calibration-panel">
      <h3>Sensors and mounting</h3>
      {bones.map((b) => {
        const pos = doc.sensor_assignment[b.name]?.position;
        const cal = doc.mounting_calibrations[b.name];
        const good = cal && cal.angle_error_deg <= MAX_ANGLE_ERROR_DEG && cal.problems.length === 0;
        return (
          <div className="joint" key={b.name}>
            <span className="joint__name">{b.name.replaceAll('_', ' ')}</span>
            <span>{pos ?? 'no sensor'}</span>
            <span className={cal ? (good ? 'quality--good' : 'quality--bad') : ''}>
              {cal ? `calibrated, poses ${cal.angle_ab_deg.toFixed(1)}° apart` : 'not calibrated'}
            </span>
          </div>
        );
      })}
      {editable && <Link to={`/s/${token}/calibrate`}>Assign sensors and calibrate…</Link>}
    </div>
  );
}
