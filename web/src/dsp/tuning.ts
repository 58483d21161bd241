/**
 * The decoder's tuning constants, read from shared/decoder.json (issue 10 item 4). Python twin:
 * server/accmocap/decode/tuning.py; both read the same file, as they read signal.json, so a
 * constant cannot drift between them. The JSON holds each one's unit and why it has its value.
 */
import table from '@shared/decoder.json';

type Group = Exclude<keyof typeof table, '$comment'>;

/** The value of one constant of shared/decoder.json. */
export function tuning<G extends Group>(group: G, name: keyof (typeof table)[G]): number {
  const entry = table[group][name] as unknown as { value: number };
  return entry.value;
}
