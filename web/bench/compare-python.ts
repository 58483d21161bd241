/**
 * Cross-check beyond the vectors: every fixture recording through the Demultiplexer (128-sample
 * blocks, the default lowLatency edges) against the Python batch decoder's frames. Not a test
 * (it needs Python's output); run from the repository root:
 *
 *   .venv/bin/python - > /tmp/python-frames.json <<'EOF'
 *   import json
 *   from pathlib import Path
 *   from accmocap.decode import decode_file
 *   out = {}
 *   for folder in sorted(Path("fixtures").iterdir()):
 *       if (folder / "recording.wav").exists():
 *           r = decode_file(folder / "recording.wav")
 *           out[folder.name] = {"t": r.t_s.tolist(), "v": r.values.astype(float).tolist(),
 *                               "f": r.flags.tolist(), "gaps": len(r.report["gaps"])}
 *   print(json.dumps(out))
 *   EOF
 *   cd web && npx vite-node bench/compare-python.ts /tmp/python-frames.json
 */
import { readFileSync } from 'node:fs';
import { Demultiplexer, FRAME_FLAGS, FRAME_STRIDE, FRAME_T, FRAME_VALUES } from '../src/dsp/demux';
import { DATA_SLOTS } from '../src/dsp/signal';
import { readWav } from '../src/dsp/wav';

interface PythonFrames {
  t: number[];
  v: number[][];
  f: number[];
  gaps: number;
}

const file = process.argv[2];
if (!file) throw new Error('usage: vite-node bench/compare-python.ts PYTHON_FRAMES.json');
const python = JSON.parse(readFileSync(file, 'utf8')) as Record<string, PythonFrames>;
const fixtures = new URL('../../fixtures/', import.meta.url);
for (const [name, e] of Object.entries(python)) {
  const wav = readWav(new Uint8Array(readFileSync(new URL(`${name}/recording.wav`, fixtures))));
  const [left, right] = wav.data as [Float32Array, Float32Array];
  const demux = new Demultiplexer(wav.sampleRateHz, { maxFramesBuffered: 1 << 16 });
  for (let i = 0; i < left.length; i += 128) {
    demux.process(left.subarray(i, i + 128), right.subarray(i, i + 128));
  }
  demux.flush();
  const status = demux.status;
  const frames = new Float64Array(status.frames * FRAME_STRIDE);
  const n = demux.readFrames(frames, status.frames);
  let worstValue = 0;
  let worstT = 0;
  let flagsDiffer = 0;
  for (let i = 0; i < Math.min(n, e.t.length); i++) {
    const o = i * FRAME_STRIDE;
    worstT = Math.max(worstT, Math.abs((frames[o + FRAME_T] as number) - (e.t[i] as number)));
    if (frames[o + FRAME_FLAGS] !== e.f[i]) flagsDiffer++;
    for (let k = 0; k < DATA_SLOTS; k++) {
      const v = (e.v[i] as number[])[k] as number;
      worstValue = Math.max(worstValue, Math.abs((frames[o + FRAME_VALUES + k] as number) - v));
    }
  }
  console.log(
    `${name.padEnd(24)} frames ${n}/${e.t.length}, worst value ${worstValue.toExponential(2)} FS, ` +
      `worst t ${worstT.toExponential(2)} s, flags differ ${flagsDiffer}, gaps ${status.gaps}/${e.gaps}`,
  );
}
