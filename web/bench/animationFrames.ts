/**
 * The animation-frame loop the browser bench pages share (review-page.ts, review-draw-page.ts,
 * solve-page.ts): `step` runs in `n` successive animation frames; for each frame, the interval
 * since the previous one (the first: since the call) and the time `step` took, in ms.
 */
export interface FrameTimes {
  /** requestAnimationFrame's timestamp minus the previous one's, per frame. */
  intervals: number[];
  /** performance.now() around `step`, per frame. */
  work: number[];
}

export function animationFrames(
  n: number,
  step: (k: number, now: number) => void,
): Promise<FrameTimes> {
  const intervals: number[] = [];
  const work: number[] = [];
  let last = performance.now();
  return new Promise((resolve) => {
    let k = 0;
    const loop = (now: number) => {
      intervals.push(now - last);
      last = now;
      const t0 = performance.now();
      step(k, now);
      work.push(performance.now() - t0);
      if (++k < n) requestAnimationFrame(loop);
      else resolve({ intervals, work });
    };
    requestAnimationFrame(loop);
  });
}
