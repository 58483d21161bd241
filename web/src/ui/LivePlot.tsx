/**
 * The 15 channels, live (issue 5, item 3): uPlot over the last seconds of frames, redrawn on
 * an animation frame when frames came in, at most 25 times a second.
 */
import { useEffect, useRef } from 'react';
import uPlot from 'uplot';
import 'uplot/dist/uPlot.min.css';
import { FrameWindow, VALUES_PER_FRAME } from '../capture/frameWindow';

const SENSOR_HUES = [210, 25, 130, 280, 350]; // one hue per sensor
const AXIS_LIGHTNESS = [38, 52, 66]; // x darker, z lighter
const AXES = ['x', 'y', 'z'];
// A redraw of 15 curves costs the page's thread more than anything else it does (measured: at
// every animation frame it was busy 81 % of the time, without a GPU), and the frames that
// thread also has to receive wait behind it. 25 redraws a second still look live.
const REDRAW_EVERY_MS = 40;

export function seriesColor(valueIndex: number): string {
  const hue = SENSOR_HUES[Math.floor(valueIndex / 3)] ?? 0;
  const lightness = AXIS_LIGHTNESS[valueIndex % 3] ?? 50;
  return `hsl(${hue} 70% ${lightness}%)`;
}

export function LivePlot({ frames, height = 260 }: { frames: FrameWindow; height?: number }) {
  const host = useRef<HTMLDivElement | null>(null);

  useEffect(() => {
    const el = host.current;
    if (!el) return;
    const series: uPlot.Series[] = [{ label: 't (s)' }];
    for (let v = 0; v < VALUES_PER_FRAME; v++) {
      series.push({
        label: `s${Math.floor(v / 3) + 1}${AXES[v % 3]}`,
        stroke: seriesColor(v),
        width: 1.25,
        points: { show: false },
      });
    }
    const plot = new uPlot(
      {
        width: Math.max(300, el.clientWidth),
        height,
        series,
        legend: { show: false },
        cursor: { show: false },
        scales: { x: { time: false } },
        axes: [
          { label: 's', stroke: 'currentColor', grid: { stroke: 'rgba(128,128,128,0.15)' } },
          {
            label: 'full scale',
            stroke: 'currentColor',
            grid: { stroke: 'rgba(128,128,128,0.15)' },
          },
        ],
      },
      frames.columns() as unknown as uPlot.AlignedData,
      el,
    );
    let drawn = -1;
    let drawnAt = 0;
    let raf = 0;
    const tick = (now: number) => {
      if (frames.total !== drawn && now - drawnAt >= REDRAW_EVERY_MS) {
        drawn = frames.total;
        drawnAt = now;
        plot.setData(frames.columns() as unknown as uPlot.AlignedData);
      }
      raf = requestAnimationFrame(tick);
    };
    raf = requestAnimationFrame(tick);
    const resize = new ResizeObserver(() =>
      plot.setSize({ width: Math.max(300, el.clientWidth), height }),
    );
    resize.observe(el);
    return () => {
      cancelAnimationFrame(raf);
      resize.disconnect();
      plot.destroy();
    };
  }, [frames, height]);

  return (
    <figure className="live-plot">
      <div ref={host} className="live-plot__canvas" data-testid="live-plot" />
      <figcaption className="live-plot__legend">
        {[0, 1, 2, 3, 4].map((s) => (
          <span key={s} className="live-plot__key">
            <span className="live-plot__swatch" style={{ background: seriesColor(s * 3) }} />
            sensor {s + 1}
          </span>
        ))}
        <span>x, y, z: darker to lighter</span>
      </figcaption>
    </figure>
  );
}
