/**
 * What the capture page's "queue" column measures (issue 9 item 7), with nothing of ours in the
 * way: an empty AudioWorklet (it only notes Date.now() and currentFrame per render quantum) on
 * the capture test's input (Chromium's fake device playing a WAV through getUserMedia, an
 * AudioContext with latencyHint 0), first on an idle page, then with busy Web Workers taking the
 * cores.
 *
 * For each quantum, offset = Date.now() - its context time; the queue column is that offset
 * beyond the least seen. The script prints the least offset in windows of 200 quanta (a floor
 * that steps up by one quantum, 2.9 ms at 44.1 kHz, each time the audio clock slips: a render
 * callback the browser's audio output missed, while the input went on arriving, so from then on
 * every sample waits that much longer in the browser's input queue), the gaps between quanta
 * (one quantum per callback: ~2.9 ms) and how far the audio clock fell behind the wall clock.
 *
 * Run from the repository root, under the shared lock (it plays real-time audio):
 *   flock /tmp/accmocap-heavy.lock node bench/audio_clock_probe.cjs [WAV] [--busy N]
 * (WAV: a stereo file for the fake device; default: a 20 s simulated take, made with the CLI).
 */
const { execFileSync } = require('node:child_process');
const fs = require('node:fs');
const http = require('node:http');
const os = require('node:os');
const path = require('node:path');
const { chromium } = require('playwright');

const QUANTA = 4000; // ~11.6 s at 44.1 kHz
const args = process.argv.slice(2);
const busyAt = args.indexOf('--busy');
const busy = busyAt >= 0 ? Number(args[busyAt + 1]) : 4;
const dir = fs.mkdtempSync(path.join(os.tmpdir(), 'accmocap-clock-'));
let wav = args.find((a, i) => !a.startsWith('--') && i !== busyAt + 1);
if (!wav) {
  wav = path.join(dir, 'take.wav');
  execFileSync('.venv/bin/accmocap', [
    'simulate', '--motion', 'static', '--profile', 'laptop', '--duration', '20', '-o', wav,
  ]);
}

const files = {
  '/': `<!doctype html><script>
window.probe = async (busy) => {
  const workers = [];
  for (let i = 0; i < busy; i++) {
    const w = new Worker('busy.js');
    w.postMessage(15000);
    workers.push(w);
  }
  const ctx = new AudioContext({ latencyHint: 0 });
  await ctx.audioWorklet.addModule('probe.js');
  const node = new AudioWorkletNode(ctx, 'probe', {
    numberOfInputs: 1, numberOfOutputs: 1, outputChannelCount: [1],
    channelCount: 2, channelCountMode: 'explicit',
  });
  const stream = await navigator.mediaDevices.getUserMedia({ audio: {
    echoCancellation: false, noiseSuppression: false, autoGainControl: false, channelCount: 2 } });
  const mute = ctx.createGain();
  mute.gain.value = 0;
  ctx.createMediaStreamSource(stream).connect(node);
  node.connect(mute).connect(ctx.destination);
  const got = await new Promise((resolve) => (node.port.onmessage = (e) => resolve(e.data)));
  workers.forEach((w) => w.terminate());
  stream.getTracks().forEach((t) => t.stop());
  const sampleRate = ctx.sampleRate;
  await ctx.close();
  return { ...got, sampleRate };
};
</script>`,
  '/probe.js': `class Probe extends AudioWorkletProcessor {
  constructor() { super(); this.t = []; this.f = []; }
  process() {
    this.t.push(Date.now());
    this.f.push(currentFrame);
    if (this.t.length === ${QUANTA}) this.port.postMessage({ t: this.t, f: this.f });
    return true;
  }
}
registerProcessor('probe', Probe);`,
  '/busy.js': `onmessage = (e) => {
  const until = Date.now() + e.data;
  let x = 0;
  while (Date.now() < until) for (let i = 0; i < 1e5; i++) x += Math.sqrt(i);
  postMessage(x);
};`,
};

function summarise(label, { t, f, sampleRate }) {
  const skip = 5; // the first callbacks come while the context starts
  const off = t.map((ms, i) => ms - (f[i] / sampleRate) * 1000).slice(skip);
  const least = Math.min(...off);
  const floors = [];
  for (let i = 0; i + 200 <= off.length; i += 200) {
    floors.push(Number((Math.min(...off.slice(i, i + 200)) - least).toFixed(1)));
  }
  const gaps = {};
  for (let i = skip + 1; i < t.length; i++) gaps[t[i] - t[i - 1]] = (gaps[t[i] - t[i - 1]] ?? 0) + 1;
  const wallMs = t[t.length - 1] - t[skip];
  const audioMs = ((f[f.length - 1] - f[skip]) / sampleRate) * 1000;
  const quantumMs = (128 / sampleRate) * 1000;
  const sorted = off.map((o) => o - least).sort((a, b) => a - b);
  console.log(
    `${label}: queue median ${sorted[sorted.length >> 1].toFixed(2)} ms, ` +
      `audio clock behind the wall clock by ${(wallMs - audioMs).toFixed(1)} ms ` +
      `(${Math.round((wallMs - audioMs) / quantumMs)} quanta slipped in ${(wallMs / 1000).toFixed(1)} s)`,
  );
  console.log(`  floor of the offset per 200 quanta (ms): ${floors.join(' ')}`);
  console.log(`  ms between quanta: ${JSON.stringify(gaps)}`);
}

const server = http.createServer((req, res) => {
  const body = files[req.url];
  if (body === undefined) {
    res.statusCode = 404;
    res.end();
    return;
  }
  res.setHeader('Content-Type', req.url.endsWith('.js') ? 'text/javascript' : 'text/html');
  res.end(body);
});

server.listen(0, '127.0.0.1', async () => {
  const browser = await chromium.launch({
    executablePath: process.env.ACCMOCAP_CHROMIUM ?? '/usr/bin/chromium',
    args: [
      '--no-sandbox',
      '--disable-gpu',
      '--use-fake-ui-for-media-stream',
      '--use-fake-device-for-media-stream',
      `--use-file-for-fake-audio-capture=${wav}`,
    ],
  });
  try {
    const page = await browser.newPage();
    await page.goto(`http://127.0.0.1:${server.address().port}/`);
    summarise('idle page', await page.evaluate((n) => window.probe(n), 0));
    summarise(`${busy} busy workers`, await page.evaluate((n) => window.probe(n), busy));
  } finally {
    await browser.close();
    server.close();
    fs.rmSync(dir, { recursive: true, force: true });
  }
});
