/**
 * /capture (issue 5, item 3): pick the line-in, Start capture, watch the lock, the levels and
 * the 15 channels, Stop capture. The take uploads while it records (capture/liveUpload.ts) and
 * is decoded on the server like any upload.
 */
import { useCallback, useEffect, useMemo, useRef, useState } from 'react';
import { Link } from 'react-router-dom';
import { describeProgress, watchRecording } from '../api/recordingEvents';
import type { JobEvent } from '../api/client';
import {
  CaptureSession,
  listInputDevices,
  whyCaptureUnsupported,
  type InputDevice,
  type LiveStatus,
} from '../capture/captureSession';
import { FrameWindow } from '../capture/frameWindow';
import { LatencyStats, type LatencySummary } from '../capture/latencyStats';
import {
  finishUnfinished,
  forgetUnfinished,
  unfinishedCaptures,
  type LiveUploadState,
  type UnfinishedCapture,
} from '../capture/liveUpload';
import { formatStatus, type StatusLine } from '../capture/statusText';
import { secondsInWav } from '../capture/wavStream';
import { currentBoardId, setCurrentBoardId } from '../session/boards';
import { BoardChooser } from './BoardChooser';
import { LevelMeter } from './LevelMeter';
import { LivePlot } from './LivePlot';
import { CYCLE_HZ_TOLERANCE, NOMINAL_CYCLE_HZ } from '../dsp/signal';
import { Button, Input, Select, StatusLine as Status } from './kit/kit';
import { ProgressBar } from './ProgressBar';
import './pages.css';

declare global {
  interface Window {
    /** For browser tests: the frames the page received live (the plot's last seconds). */
    __accmocapCapture?: {
      liveFrames(): { t: number[]; values: number[][]; capacity: number };
    };
  }
}

type Phase = 'idle' | 'starting' | 'capturing' | 'stopping' | 'stopped';
type LatencyPart = 'quantum' | 'queue' | 'delivery' | 'total';

function summarise(
  stats: Record<LatencyPart, LatencyStats>,
): Record<LatencyPart, LatencySummary> | null {
  const out: Partial<Record<LatencyPart, LatencySummary>> = {};
  for (const part of Object.keys(stats) as LatencyPart[]) {
    const summary = stats[part].summary();
    if (!summary) return null;
    out[part] = summary;
  }
  return out as Record<LatencyPart, LatencySummary>;
}

/** data-total-median-ms="3.41" and so on, and data-count (messages measured), for the browser test. */
function latencyAttributes(latency: Record<LatencyPart, LatencySummary>): Record<string, string> {
  const attrs: Record<string, string> = { 'data-count': String(latency.total.count) };
  for (const part of Object.keys(latency) as LatencyPart[]) {
    const s = latency[part];
    attrs[`data-${part}-median-ms`] = s.medianMs.toFixed(2);
    attrs[`data-${part}-p95-ms`] = s.p95Ms.toFixed(2);
    attrs[`data-${part}-max-ms`] = s.maxMs.toFixed(2);
  }
  return attrs;
}

const PLOT_SECONDS = 10;
// a frame this little behind the quantum that finished it means the backlog of the lock is gone
// (its frames are seconds behind); not the queue column, which a slipped audio clock raises
const CAUGHT_UP_MS = 10;
// frames: the nominal rate at the top of its tolerance
const PLOT_CAPACITY = Math.ceil(PLOT_SECONDS * NOMINAL_CYCLE_HZ * (1 + CYCLE_HZ_TOLERANCE));

function defaultName(): string {
  const d = new Date();
  const pad = (n: number) => String(n).padStart(2, '0');
  return `Live take ${d.getFullYear()}-${pad(d.getMonth() + 1)}-${pad(d.getDate())} ${pad(d.getHours())}:${pad(d.getMinutes())}`;
}

export function CapturePage() {
  const [phase, setPhase] = useState<Phase>('idle');
  const [error, setError] = useState<string | null>(null);
  const [devices, setDevices] = useState<InputDevice[]>([]);
  const [deviceId, setDeviceId] = useState<string>('');
  // the board the take is recorded with: it knows its serials from it (kept in this browser)
  const [boardId, setBoardId] = useState<string | null>(() => currentBoardId());
  const [name, setName] = useState(defaultName);
  const [live, setLive] = useState<LiveStatus | null>(null);
  const [upload, setUpload] = useState<LiveUploadState | null>(null);
  const [recordingId, setRecordingId] = useState<string | null>(null);
  const [decode, setDecode] = useState<JobEvent | null>(null);
  const [latency, setLatency] = useState<Record<LatencyPart, LatencySummary> | null>(null);
  const [frameCount, setFrameCount] = useState(0);
  const [sampleRateHz, setSampleRateHz] = useState<number | null>(null);
  const [leftovers, setLeftovers] = useState<UnfinishedCapture[]>(() => unfinishedCaptures());
  const session = useRef<CaptureSession | null>(null);
  const frames = useMemo(() => new FrameWindow(PLOT_CAPACITY), []);
  const unsupported = useMemo(() => whyCaptureUnsupported(), []);
  const caughtUp = useRef(false); // the decoder has caught up with the audio since the lock
  const latencyStats = useMemo(
    () => ({
      quantum: new LatencyStats(),
      queue: new LatencyStats(),
      delivery: new LatencyStats(),
      total: new LatencyStats(),
    }),
    [],
  );

  const refreshDevices = useCallback(async () => {
    try {
      setDevices(await listInputDevices());
    } catch {
      setDevices([]);
    }
  }, []);

  useEffect(() => {
    void refreshDevices();
    const onChange = () => void refreshDevices();
    navigator.mediaDevices?.addEventListener?.('devicechange', onChange);
    return () => navigator.mediaDevices?.removeEventListener?.('devicechange', onChange);
  }, [refreshDevices]);

  // Leaving the page mid-take stops it and saves what was captured. (Closing the tab cannot
  // wait for that: what was sent stays on the server, offered for finishing on the next visit.)
  const mounted = useRef(true);
  useEffect(() => {
    mounted.current = true;
    return () => {
      mounted.current = false;
      void session.current?.stop().catch(() => undefined);
    };
  }, []);

  useEffect(() => {
    window.__accmocapCapture = {
      liveFrames: () => {
        const [t, ...values] = frames.columns();
        return {
          t: Array.from(t ?? []),
          values: values.map((c) => Array.from(c)),
          capacity: frames.capacity,
        };
      },
    };
    return () => {
      delete window.__accmocapCapture;
    };
  }, [frames]);

  useEffect(() => {
    if (!recordingId) return;
    return watchRecording(recordingId, setDecode);
  }, [recordingId]);

  const start = async () => {
    setError(null);
    setPhase('starting');
    setLive(null);
    setUpload(null);
    setRecordingId(null);
    setDecode(null);
    setLatency(null);
    Object.values(latencyStats).forEach((st) => st.clear());
    caughtUp.current = false;
    frames.clear();
    setFrameCount(0);
    try {
      const s = await CaptureSession.start(
        { deviceId: deviceId || null, name: name.trim() || defaultName(), board: boardId },
        {
          onFrames: (f, count, lat) => {
            frames.push(f, count);
            // Steady state only: the frames of the analysis window, and those that queued
            // behind it, all come out at the lock, seconds after their cycles.
            if (lat && !caughtUp.current && lat.quantumMs < CAUGHT_UP_MS) caughtUp.current = true;
            if (lat && caughtUp.current) {
              latencyStats.quantum.add(lat.quantumMs);
              latencyStats.queue.add(lat.queueMs);
              latencyStats.delivery.add(lat.deliveryMs);
              latencyStats.total.add(lat.totalMs);
            }
          },
          onStatus: (status) => {
            setLive(status);
            setFrameCount(frames.total);
            setLatency(summarise(latencyStats));
          },
          onUpload: setUpload,
        },
      );
      if (!mounted.current) {
        void s.stop().catch(() => undefined); // the page was left while the input opened
        return;
      }
      session.current = s;
      setSampleRateHz(s.sampleRateHz);
      setPhase('capturing');
      void refreshDevices(); // labels appear once permission is granted
      if (!deviceId && s.deviceId) setDeviceId(s.deviceId);
    } catch (e) {
      setError((e as Error).message);
      setPhase('idle');
    }
  };

  const stop = async () => {
    const s = session.current;
    if (!s) return;
    setPhase('stopping');
    try {
      const id = await s.stop();
      setRecordingId(id);
    } catch (e) {
      setError(`the take could not be saved: ${(e as Error).message}`);
    } finally {
      session.current = null;
      setPhase('stopped');
      setFrameCount(frames.total);
    }
  };

  const finishLeftover = async (c: UnfinishedCapture) => {
    try {
      const id = await finishUnfinished(c);
      setRecordingId(id);
      setError(null);
    } catch (e) {
      setError((e as Error).message);
    }
    setLeftovers(unfinishedCaptures());
  };

  const line: StatusLine =
    (phase === 'stopping' || phase === 'stopped') && live
      ? { tone: 'waiting', text: `Stopped · ${live.capturedSeconds.toFixed(1)} s captured` }
      : live
        ? formatStatus(live.status, live.channels, live.verdict)
        : phase === 'starting'
          ? { tone: 'waiting', text: 'Opening the audio input…' }
          : phase === 'capturing'
            ? { tone: 'waiting', text: 'Waiting for audio' }
            : { tone: 'waiting', text: 'Not capturing' };
  const capturing = phase === 'capturing';
  const busy = phase === 'starting' || phase === 'stopping';

  return (
    <section className="page capture">
      <h1>Live capture</h1>
      <p className="page__lede">
        Plug the board into the line-in, pick it below and press Start capture. The take is uploaded
        while it records, so a closed tab or a lost connection loses at most the last seconds. To
        see the skeleton move live, open a calibrated session and press “Live from the line-in”
        there.
      </p>
      {unsupported ? <Status tone="problem">{unsupported}</Status> : null}

      <BoardChooser
        value={boardId}
        disabled={capturing || busy}
        onChange={(id) => {
          setBoardId(id);
          setCurrentBoardId(id);
        }}
        onBoards={(list) => {
          if (boardId && !list.some((b) => b.id === boardId)) {
            setBoardId(null);
            setCurrentBoardId(null);
          }
        }}
        hint="The take is given this board: it knows its sensors' serials from it."
      />

      <div className="capture__controls">
        <Select
          label="Input"
          aria-label="Input device"
          value={deviceId}
          onChange={(e) => setDeviceId(e.target.value)}
          disabled={capturing || busy}
          options={[
            { value: '', label: 'Default input' },
            ...devices
              .filter((d) => d.deviceId && d.deviceId !== 'default')
              .map((d) => ({ value: d.deviceId, label: d.label })),
          ]}
        />
        <Input
          label="Name"
          value={name}
          onChange={(e) => setName(e.target.value)}
          disabled={capturing || busy}
          maxLength={200}
        />
        <div className="capture__buttons">
          <Button
            variant="primary"
            onClick={() => void start()}
            disabled={capturing || busy || Boolean(unsupported)}
          >
            Start capture
          </Button>
          <Button onClick={() => void stop()} disabled={!capturing}>
            Stop capture
          </Button>
        </div>
      </div>

      {error ? <Status tone="problem">{error}</Status> : null}

      <div className={`monitor monitor--${line.tone}`}>
        <p className="monitor__status" role="status" data-testid="capture-status">
          <span className="monitor__dot" aria-hidden="true" />
          {line.text}
        </p>
        <div className="monitor__meters">
          <LevelMeter
            label="L (data)"
            peakFs={live?.levels.peakFs[0] ?? 0}
            rmsFs={live?.levels.rmsFs[0] ?? 0}
          />
          <LevelMeter
            label="R (sync)"
            peakFs={live?.levels.peakFs[1] ?? 0}
            rmsFs={live?.levels.rmsFs[1] ?? 0}
          />
        </div>
        <dl className="monitor__facts">
          <div>
            <dt>captured</dt>
            <dd data-testid="captured-seconds">{(live?.capturedSeconds ?? 0).toFixed(1)} s</dd>
          </div>
          <div>
            <dt>frames</dt>
            <dd data-testid="frame-count">{frameCount}</dd>
          </div>
          <div>
            <dt>sample rate</dt>
            <dd>{sampleRateHz ? `${sampleRateHz} Hz` : '–'}</dd>
          </div>
          <div>
            <dt>frame latency after its cycle (median / 95 %)</dt>
            <dd
              data-testid="frame-latency"
              {...(latency ? latencyAttributes(latency) : {})}
              title={
                latency
                  ? `to the end of its quantum ${latency.quantum.medianMs.toFixed(1)} ms, ` +
                    `to the decoder ${latency.queue.medianMs.toFixed(1)} ms (the browser's audio input queue, one quantum longer for each render callback it missed), ` +
                    `to the page ${latency.delivery.medianMs.toFixed(1)} ms (medians)`
                  : undefined
              }
            >
              {latency
                ? `${latency.total.medianMs.toFixed(1)} / ${latency.total.p95Ms.toFixed(1)} ms`
                : '–'}
            </dd>
          </div>
        </dl>
      </div>

      <LivePlot frames={frames} />

      <UploadLine upload={upload} sampleRateHz={sampleRateHz} />

      {recordingId ? (
        <div className="notice" data-testid="capture-result">
          <p>
            Saved as recording <Link to="/recordings">{recordingId}</Link>:{' '}
            <span data-testid="capture-decode">
              {decode ? describeProgress(decode) : 'queued for decoding'}
            </span>
          </p>
          <ProgressBar
            label="decoding"
            value={decode?.status === 'done' ? 1 : (decode?.progress ?? 0)}
            tone={
              decode?.status === 'failed' ? 'problem' : decode?.status === 'done' ? 'ok' : 'normal'
            }
          />
        </div>
      ) : null}

      {leftovers.length > 0 && !capturing ? (
        <div className="notice">
          <p>Takes a closed tab left unfinished (their audio is on the server):</p>
          <ul className="leftovers">
            {leftovers.map((c) => (
              <li key={c.url}>
                {c.name} (started {new Date(c.startedAt).toLocaleString()}){' '}
                <Button onClick={() => void finishLeftover(c)}>Finish it</Button>{' '}
                <Button
                  variant="quiet"
                  onClick={() => {
                    forgetUnfinished(c.url);
                    setLeftovers(unfinishedCaptures());
                  }}
                >
                  Forget
                </Button>
              </li>
            ))}
          </ul>
        </div>
      ) : null}
    </section>
  );
}

function UploadLine({
  upload,
  sampleRateHz,
}: {
  upload: LiveUploadState | null;
  sampleRateHz: number | null;
}) {
  if (!upload || !sampleRateHz) return null;
  const sent = secondsInWav(upload.sentBytes, sampleRateHz);
  const queued = secondsInWav(upload.queuedBytes, sampleRateHz);
  const tone = upload.phase === 'failed' || upload.phase === 'retrying' ? 'problem' : 'normal';
  return (
    <div className={`upload-line upload-line--${tone}`} data-testid="capture-upload">
      <span>
        Upload: {sent.toFixed(1)} s of {queued.toFixed(1)} s on the server · {upload.message}
      </span>
      <ProgressBar label="live upload" value={queued > 0 ? sent / queued : 0} tone={tone} />
    </div>
  );
}
