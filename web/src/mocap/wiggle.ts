/**
 * Which sensor is moving (sensor assignment: wiggle a limb and the app highlights its sensor):
 * per sensor, the energy of the change of its reading, smoothed over about half a second; the
 * most active sensor wins when it is clearly (`dominance` times) above the next.
 * Allocation-free per frame.
 */
import { DATA_SLOTS, NOMINAL_CYCLE_HZ, SENSORS } from '../dsp/signal';

export class WiggleDetector {
  readonly activity = new Float64Array(SENSORS); // g² per frame, smoothed
  private readonly last = new Float64Array(DATA_SLOTS);
  private started = false;
  private readonly alpha: number;

  constructor(
    frameHz = NOMINAL_CYCLE_HZ, // Hz: the frames' measured rate where known
    smoothingS = 0.5,
    readonly dominance = 3,
    readonly minActivityG2 = 1e-4,
  ) {
    this.alpha = 1 - Math.exp(-1 / (frameHz * smoothingS));
  }

  /** One frame of DATA_SLOTS values (g or full scale): the moving sensor (0..4) or −1. */
  push(values: ArrayLike<number>): number {
    if (!this.started) {
      for (let c = 0; c < DATA_SLOTS; c++) this.last[c] = values[c] as number;
      this.started = true;
      return -1;
    }
    for (let s = 0; s < SENSORS; s++) {
      let e = 0;
      for (let a = 0; a < 3; a++) {
        const c = 3 * s + a;
        const d = (values[c] as number) - (this.last[c] as number);
        this.last[c] = values[c] as number;
        e += d * d;
      }
      this.activity[s] =
        (this.activity[s] as number) + this.alpha * (e - (this.activity[s] as number));
    }
    return this.moving();
  }

  moving(): number {
    let best = -1;
    let first = 0;
    let second = 0;
    for (let s = 0; s < 5; s++) {
      const v = this.activity[s] as number;
      if (v > first) {
        second = first;
        first = v;
        best = s;
      } else if (v > second) second = v;
    }
    return first > this.minActivityG2 && first > this.dominance * second ? best : -1;
  }
}
