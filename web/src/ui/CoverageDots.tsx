/** The range sweep's coverage of a sensor's directions, as the wizard shows it. */
import { Coverage } from '../mocap/coverage';

/** The coverage sphere: the sweep's 32 directions, seen from above (z up) and below. */
export function CoverageDots({
  fraction,
  hits,
}: {
  fraction: number;
  hits: Uint8Array | undefined;
}) {
  const c = new Coverage();
  return (
    <svg width={92} height={44} role="img" aria-label={`coverage ${Math.round(100 * fraction)} %`}>
      {[0, 1].map((side) => (
        <circle key={side} cx={22 + 48 * side} cy={22} r={20} fill="none" stroke="#556070" />
      ))}
      {Array.from({ length: c.count }, (_, i) => {
        const x = c.directions[3 * i] as number;
        const y = c.directions[3 * i + 1] as number;
        const z = c.directions[3 * i + 2] as number;
        const side = z >= 0 ? 0 : 1;
        return (
          <circle
            key={i}
            cx={22 + 48 * side + 18 * x}
            cy={22 - 18 * y}
            r={2.6}
            fill={hits?.[i] ? '#2ec27e' : '#39404c'}
          />
        );
      })}
    </svg>
  );
}
