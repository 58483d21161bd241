/**
 * How much of the audio thread the live demultiplexer takes (not a timed test; run with
 * `npm run bench` from web/). A generated board recording (src/dsp/boardModel.ts: second-order
 * 10 Hz coupling, a little noise) is fed in 128-sample render quanta, as an AudioWorklet would:
 *
 * - the real-time factor of the streaming path (target >= 300x in Node: under 0.4 % of the
 *   audio thread's budget) and the time per 128-sample quantum;
 * - the analysis, once, at the end of its window (it runs inside one process() call);
 * - the latency from a cycle's end (its closing falling edge) to its frame being readable;
 * - as the capture worklet runs it (analysis handed out, answered 2 s later, the backlog caught
 *   up 16 quanta a call): the slowest process() call of the whole take, analysis included.
 *
 * The real-time factor is given on the wall clock (the time inside process() calls; the best of
 * three runs) and on the process's CPU time (which a busy shared machine does not inflate).
 */
import { answerAnalysis, type AnalysisRequest } from '../src/dsp/analysisHandoff';
import { boardSignal } from '../src/dsp/boardModel';
import { Demultiplexer, FRAME_STRIDE, FRAME_T } from '../src/dsp/demux';

const QUANTUM = 128; // samples per AudioWorklet render quantum
const DURATION_S = 60;
const ANALYSIS_S = 3; // what the live capture page asks for

interface Run {
  fs: number;
  rtf: number; // audio seconds per wall-clock second of process() calls
  cpuRtf: number; // audio seconds per CPU second of the whole streaming loop (the bench's own reading included)
  quantumMeanUs: number;
  quantumP99Us: number;
  quantumMaxUs: number;
  analysisMs: number;
  latencyMaxSamples: number;
  latencyMedianSamples: number;
  frames: number;
  ringing: boolean;
}

function run(fs: number, lowLatency = true): Run {
  const board = boardSignal({ sampleRateHz: fs, durationS: DURATION_S, cornerHz: 10, seed: 7 });
  const { left, right } = board;
  const demux = new Demultiplexer(fs, {
    analysisSeconds: ANALYSIS_S,
    maxFramesBuffered: 256,
    lowLatency,
  });
  const out = new Float64Array(64 * FRAME_STRIDE);
  const times = new Float64Array(Math.ceil(left.length / QUANTUM));
  let quanta = 0;
  const latencies: number[] = [];
  let analysisMs = 0;
  let streamMs = 0;
  let streamSamples = 0;
  const analysisEnd = Math.trunc(ANALYSIS_S * fs);
  const period = fs / board.cycleHz; // samples
  let frames = 0;
  let cpuStart: NodeJS.CpuUsage | null = null;
  for (let i = 0; i < left.length; i += QUANTUM) {
    if (i >= analysisEnd && cpuStart === null) cpuStart = process.cpuUsage();
    const l = left.subarray(i, i + QUANTUM);
    const r = right.subarray(i, i + QUANTUM);
    const t0 = performance.now();
    demux.process(l, r);
    const dt = performance.now() - t0;
    const fed = i + l.length;
    if (i < analysisEnd && fed >= analysisEnd) analysisMs = dt;
    else if (i >= analysisEnd) {
      times[quanta++] = dt;
      streamMs += dt;
      streamSamples += l.length;
    }
    // the capture shell drains every frame after each quantum
    for (let n = demux.readFrames(out, 64); n > 0; n = demux.readFrames(out, 64)) {
      for (let f = 0; f < n; f++) {
        const end = (out[f * FRAME_STRIDE + FRAME_T] as number) * fs + period;
        if (i >= analysisEnd) latencies.push(fed - end);
      }
      frames += n;
    }
  }
  const cpu = process.cpuUsage(cpuStart ?? undefined);
  const cpuMs = (cpu.user + cpu.system) / 1000;
  demux.flush();
  const sorted = Array.from(times.subarray(0, quanta)).sort((a, b) => a - b);
  latencies.sort((a, b) => a - b);
  const pick = (v: number[], q: number): number =>
    v[Math.min(v.length - 1, Math.floor(q * v.length))] as number;
  return {
    fs,
    rtf: streamSamples / fs / (streamMs / 1000),
    cpuRtf: streamSamples / fs / (cpuMs / 1000),
    quantumMeanUs: (streamMs / quanta) * 1000,
    quantumP99Us: pick(sorted, 0.99) * 1000,
    quantumMaxUs: pick(sorted, 1) * 1000,
    analysisMs,
    latencyMaxSamples: pick(latencies, 1),
    latencyMedianSamples: pick(latencies, 0.5),
    frames,
    ringing: demux.status.ringingCorrected,
  };
}

// warm the JIT up on a short run first, so the figures are the steady state
run(48000);
const REPEATS = 3; // the machine is shared: the best of three is the decoder's own speed
for (const [fs, lowLatency] of [
  [48000, true],
  [48000, false],
  [44100, true],
  [96000, true],
  [8000, true],
] as const) {
  const runs = Array.from({ length: REPEATS }, () => run(fs, lowLatency));
  const r = runs.reduce((a, b) => (b.rtf > a.rtf ? b : a));
  const budgetUs = (QUANTUM / fs) * 1e6;
  console.log(
    `${(fs / 1000).toString().padStart(5)} kHz${r.ringing ? ' (ringing corrected)' : ''}` +
      `${lowLatency ? '' : ' (lowLatency off: the batch edge rule)'}: ` +
      `real-time factor ${r.rtf.toFixed(0)}x wall (runs ${runs.map((x) => x.rtf.toFixed(0)).join(', ')}), ` +
      `${r.cpuRtf.toFixed(0)}x CPU time; ` +
      `per 128-sample quantum ${r.quantumMeanUs.toFixed(1)} us mean, ` +
      `${r.quantumP99Us.toFixed(1)} us p99, ${r.quantumMaxUs.toFixed(0)} us max ` +
      `(budget ${budgetUs.toFixed(0)} us: ${((100 * r.quantumMeanUs) / budgetUs).toFixed(2)} %); ` +
      `analysis of ${ANALYSIS_S} s once: ${r.analysisMs.toFixed(0)} ms; ` +
      `latency cycle end -> frame readable: median ${r.latencyMedianSamples.toFixed(0)}, max ${r.latencyMaxSamples.toFixed(0)} samples ` +
      `(${((1000 * r.latencyMaxSamples) / fs).toFixed(2)} ms, ${(r.latencyMaxSamples / QUANTUM).toFixed(2)} quanta); ${r.frames} frames`,
  );
}

/** The slowest process() calls with the analysis handed out (what the audio thread sees). */
function runHandOff(fs: number): { maxUs: number; p999Us: number; frames: number } {
  const board = boardSignal({ sampleRateHz: fs, durationS: 20, cornerHz: 10, seed: 7 });
  const answerAfter = Math.round((2 * fs) / QUANTUM); // quanta: the worker's 2 s of analysis
  let pending: { due: number; request: AnalysisRequest } | null = null;
  let quantum = 0;
  const demux = new Demultiplexer(fs, {
    analysisSeconds: ANALYSIS_S,
    maxFramesBuffered: 4096,
    handOff: (request) => (pending = { due: quantum + answerAfter, request }),
  });
  const out = new Float64Array(512 * FRAME_STRIDE);
  const times: number[] = [];
  let frames = 0;
  for (let i = 0; i < board.left.length; i += QUANTUM, quantum++) {
    if (pending !== null && (pending as { due: number }).due <= quantum) {
      const p = pending as { request: AnalysisRequest };
      pending = null;
      demux.acceptAnalysis(answerAnalysis(p.request)); // the answer arrives between quanta
    }
    const t0 = performance.now();
    demux.process(board.left.subarray(i, i + QUANTUM), board.right.subarray(i, i + QUANTUM));
    times.push(performance.now() - t0);
    frames += demux.readFrames(out, 512);
  }
  times.sort((a, b) => a - b);
  return {
    maxUs: (times[times.length - 1] as number) * 1000,
    p999Us: (times[Math.floor(0.999 * times.length)] as number) * 1000,
    frames,
  };
}

for (const fs of [44100, 48000, 96000]) {
  const runs = Array.from({ length: REPEATS }, () => runHandOff(fs));
  const r = runs.reduce((a, b) => (b.maxUs < a.maxUs ? b : a));
  const budgetUs = (QUANTUM / fs) * 1e6;
  console.log(
    `${(fs / 1000).toString().padStart(5)} kHz, analysis handed out (as in the worklet): slowest ` +
      `process() of a 20 s take ${r.maxUs.toFixed(0)} us, p99.9 ${r.p999Us.toFixed(0)} us ` +
      `(budget ${budgetUs.toFixed(0)} us); ${r.frames} frames`,
  );
}
