// What the live view costs in headless Debian Chromium (software rendering): the 8 live channels at
// 2 kHz in 40-sample frames at 50 Hz, drawn as two orbits and the position and current traces. Over
// `--seconds` (default 30) it reads the CPU time of every Chromium process from /proc (renderer, GPU
// process, browser), the renderer main thread's busy time from the Performance domain
// (Performance.getMetrics TaskDuration), the page's animation frame rate and the live view's redraws.
// A measurement, not a test: run by hand; the figures go to docs/ui.md ("Performance").
//
//   node tests/browser/bench_live.mjs [--seconds 30] [--synthetic] [--route '#/dashboard'] [--load N]
//                                     [--full-rate | --divider N] [--nice N] [--fifo] [--web DIR]
//                                     [--profile]
// Default source: a real bc-server (BC_SERVER_BIN, default build/release/server/bc-server) with the
// twin levitating, the dashboard signed in as a viewer. --synthetic: no server; the live view alone on
// a page served from disk, fed with telemetry frames built byte by byte in a worker and decoded by the
// UI's own decoder (the renderer's cost without a server competing for the cores). --route '#/runs'
// measures a page without the live view; --load N runs N busy processes meanwhile
// (tests/browser/cpu_load_harness.mjs); --full-rate holds the redraw rate at its top (no stepping
// down on a busy machine), --divider N at one redraw in N frame times; --nice N runs Chromium's processes
// at niceness N (root for N < 0: on a loaded machine the browser then gets the CPU it asks for, so
// the CPU time read is what the view costs rather than the share the scheduler left it); --fifo runs
// them at SCHED_FIFO priority 1 instead (root; below the realtime loop's 80, above every normal
// task: the same purpose on a machine too loaded for niceness to be enough); --web DIR serves
// another checkout's web/ (to measure before and after a change); --profile adds the page's
// JavaScript functions by self time (CDP Profiler) over the measured window.
import { join } from 'node:path';
import { readdirSync } from 'node:fs';
import { execFileSync } from 'node:child_process';
import { loadavg, cpus, setPriority } from 'node:os';
import { startServer, api, rigState, waitRig, activateLqr } from './server_harness.mjs';
import { repo, launchChromium, serveWeb, signIn, go, chromiumProcesses, processCpuSeconds, threadCpuSeconds } from './chromium_harness.mjs';
import { cpuLoad } from './cpu_load_harness.mjs';

const arg = (name, dflt) => { const i = process.argv.indexOf(`--${name}`); return i < 0 ? dflt : process.argv[i + 1]; };
const seconds = Number(arg('seconds', 30));
const route = String(arg('route', '#/dashboard'));
const loadProcs = Number(arg('load', 0));
const web = arg('web', join(repo, 'web'));
const synthetic = process.argv.includes('--synthetic');
const divider = Number(arg('divider', 1));
const fullRate = process.argv.includes('--full-rate') || process.argv.includes('--divider');
const niceness = arg('nice', null);
const fifo = process.argv.includes('--fifo');
const profile = process.argv.includes('--profile');
const bin = process.env.BC_SERVER_BIN || join(repo, 'build', 'release', 'server', 'bc-server');

/** The page's JavaScript by self time (share of the profile's samples), top 20: where a redraw's time goes. */
function selfTimes(prof) {
  const byId = new Map(prof.nodes.map(n => [n.id, n]));
  const count = new Map();
  for (const id of prof.samples) count.set(id, (count.get(id) || 0) + 1);
  const total = prof.samples.length, out = {};
  for (const [id, c] of count) {
    const f = byId.get(id).callFrame;
    const key = `${f.functionName || '(anonymous)'} ${f.url.split('/').pop()}:${f.lineNumber + 1}`;
    out[key] = (out[key] || 0) + c;
  }
  return Object.fromEntries(Object.entries(out).sort((a, b) => b[1] - a[1]).slice(0, 20).map(([k, c]) => [k, +(100 * c / total).toFixed(1)]));
}
const byType = (procs) => procs.reduce((m, p) => { m[p.type] = (m[p.type] || 0) + p.cpu_s; return m; }, {});
const must = async (r, what) => { const a = await r; if (a.status >= 300) throw new Error(`${what}: ${a.status} ${a.text}`); return a.json; };

/** Lifts the twin on the e2e test's LQR, ramped over 0.2 s. */
async function levitate(server) {
  await activateLqr(server);
  await must(api(server, 'operator', 'POST', '/api/rig/liftup', { profile: 'ramp', ramp_s: 0.2 }), 'lift-up');
  await waitRig(server, ['levitating'], 20000);
}

/**
 * In the page: the live view fed with frames of docs/api.md's binary layout, 40 samples every 20 ms,
 * built in a worker (as a socket's frames arrive: message events on the main thread, each decoded by
 * the UI's decoder), so the page's own timers cannot slow the source down.
 */
async function mountSynthetic(page) {
  await serveWeb(page, 'http://bench.local', '<!doctype html><link rel="stylesheet" href="/vendor/uPlot.min.css"><link rel="stylesheet" href="/css/app.css"><div id="problems"></div><main id="main"></main>', web);
  await page.goto('http://bench.local/');
  await page.evaluate(async () => {
    const { liveView } = await import('/js/live.js');
    const { stream, decodeTelemetry } = await import('/js/stream.js');
    const v = liveView({ clearance: { value: 3e-4, key: 'synthetic' } });
    document.getElementById('main').append(v.node);
    const names = ['x_d_m', 'y_d_m', 'x_nd_m', 'y_nd_m', 'i_meas_d_d_a', 'i_meas_q_d_a', 'i_meas_d_nd_a', 'i_meas_q_nd_a'];
    const source = `
      const n = 8, m = 40; let t_ns = 0n, seq = 0; const start = performance.now(); let sent = 0;
      const frame = () => {
        const buf = new ArrayBuffer(24 + 16 + 4 * n * m), dv = new DataView(buf);
        dv.setUint8(0, 1); dv.setUint8(1, 1); dv.setUint16(2, n, true); dv.setUint32(4, m, true);
        dv.setBigUint64(8, t_ns, true); dv.setUint32(16, 500000, true); dv.setUint32(20, seq++, true);
        for (let c = 0; c < n; c++) dv.setUint16(24 + 2 * c, c + 1, true);
        let off = 40;
        for (let s = 0; s < m; s++) {
          const t = Number(t_ns) * 1e-9 + s / 2000;
          for (let c = 0; c < n; c++, off += 4) {
            // a levitated rotor: a few µm of orbit plus sensor noise; dq currents near the gravity share
            const v = c < 4 ? 3e-6 * Math.sin(2 * Math.PI * 5 * t + c) + 0.3e-6 * (Math.random() - 0.5)
              : (c % 2 ? 1.97 : 0) + 0.05 * Math.sin(2 * Math.PI * 5 * t + c) + 0.02 * (Math.random() - 0.5);
            dv.setFloat32(off, v, true);
          }
        }
        t_ns += BigInt(m * 500000);
        postMessage(buf, [buf]);
      };
      setInterval(() => { while (sent * 20 <= performance.now() - start) { frame(); sent++; } }, 20);`;
    const worker = new Worker(URL.createObjectURL(new Blob([source], { type: 'text/javascript' })));
    worker.onmessage = (ev) => {
      const block = decodeTelemetry(ev.data);
      block.names = block.ids.map(id => names[id - 1]);
      stream.emit('telemetry', block);
    };
  });
  await page.waitForFunction(() => Number(document.querySelector('#orbit-d').dataset.points || 0) > 10);
}

const server = synthetic ? null : await startServer({ repo, bin, web });
let chromium = null, load = null;
try {
  // The view costs the same whether the rotor levitates or rests on the backup bearings (sensor noise
  // changes every sample either way); a wall-clock twin that trips on a loaded machine is reported
  // in the output's rig state, not fatal.
  if (server) await levitate(server).catch((e) => console.error(`lift-up: ${e.message}`));
  chromium = await launchChromium();
  const page = await chromium.context.newPage();
  if (server) {
    await signIn(page, server.url, server.tokens.viewer);
    await go(page, route, route === '#/dashboard' ? '#orbit-d' : 'main > *');
    if (route === '#/dashboard') await page.waitForFunction(() => Number(document.querySelector('#orbit-d').dataset.points || 0) > 10);
  } else await mountSynthetic(page);
  const cdp = await chromium.context.newCDPSession(page);
  await cdp.send('Performance.enable');
  if (fullRate) {
    // Hold the redraw rate at its top (every animation frame with new samples) whatever the machine.
    await page.evaluate(async (d) => { const { RedrawRate } = await import('/js/redraw_rate.js'); RedrawRate.prototype.judge = function judge() { this.divider = d; }; }, divider);
  }
  if (niceness !== null || fifo) {
    // Niceness and scheduling class are per thread on Linux: every thread of every Chromium process.
    for (const p of chromiumProcesses(chromium.userData)) {
      for (const tid of readdirSync(`/proc/${p.pid}/task`)) {
        try {
          if (niceness !== null) setPriority(Number(tid), Number(niceness));
          if (fifo) execFileSync('chrt', ['-f', '-p', '1', tid]);
        } catch { /* exited meanwhile */ }
      }
    }
  }
  if (loadProcs) load = cpuLoad(loadProcs);
  await page.waitForTimeout(3000);   // warm-up: compilation, first full paints

  const threadsOf = (procs) => Object.fromEntries(procs.filter(p => p.type === 'renderer' || p.type === 'gpu-process').map(p => [p.pid, { type: p.type, threads: threadCpuSeconds(p.pid) }]));
  const sample = async () => ({
    procs: chromiumProcesses(chromium.userData),
    threads: threadsOf(chromiumProcesses(chromium.userData)),
    m: Object.fromEntries((await cdp.send('Performance.getMetrics')).metrics.map(x => [x.name, x.value])),
    page: await page.evaluate(() => ({ ...(document.querySelector('.live')?.liveStats || {}) })),
    server: server ? processCpuSeconds(server.proc.pid) : 0, wall: performance.now(), load: loadavg()[0],
  });
  if (profile) { await cdp.send('Profiler.enable'); await cdp.send('Profiler.setSamplingInterval', { interval: 200 }); await cdp.send('Profiler.start'); }
  const before = await sample();
  await page.waitForTimeout(seconds * 1000);
  const after = await sample();
  const hot = profile ? selfTimes((await cdp.send('Profiler.stop')).profile) : null;
  const wall = (after.wall - before.wall) / 1000;
  const pct = (x) => +(100 * x / wall).toFixed(1);
  const b = byType(before.procs), a = byType(after.procs);
  // The page's renderer: the busiest one (the others are Chromium's spare and internal renderers).
  const delta = (p) => p.cpu_s - (before.procs.find(q => q.pid === p.pid)?.cpu_s || 0);
  const pageRenderer = after.procs.filter(p => p.type === 'renderer').sort((x, y) => delta(y) - delta(x))[0];
  const renderer = pageRenderer ? delta(pageRenderer) : 0;
  // Per thread, the page's renderer and the GPU process: where the time goes (threads above 0.5 %).
  const threadPct = (pid) => {
    const a = after.threads[pid]?.threads || {}, b = before.threads[pid]?.threads || {};
    return Object.fromEntries(Object.entries(a).map(([k, v]) => [k, pct(v - (b[k] || 0))]).filter(([, v]) => v >= 0.5).sort((x, y) => y[1] - x[1]));
  };
  const gpu = after.procs.find(p => p.type === 'gpu-process');
  const state = server ? await rigState(server) : null;
  console.log(JSON.stringify({
    source: synthetic ? 'synthetic' : 'bc-server', web, full_rate: fullRate, divider: fullRate ? divider : null, chromium_nice: niceness === null ? 0 : Number(niceness), chromium_fifo: fifo, route: synthetic ? null : route, seconds: +wall.toFixed(1),
    load_avg_1min: [before.load, after.load].map(v => +v.toFixed(2)), cores: cpus().length, busy_processes: loadProcs,
    page_renderer_cpu_pct_of_one_core: pct(renderer),
    cpu_pct_of_one_core_by_process_type: Object.fromEntries(Object.keys(a).map(k => [k, pct(a[k] - (b[k] || 0))])),
    renderer_threads_pct: pageRenderer ? threadPct(pageRenderer.pid) : null,
    gpu_process_threads_pct: gpu ? threadPct(gpu.pid) : null,
    renderer_main_thread_busy_pct: pct(after.m.TaskDuration - before.m.TaskDuration),
    script_pct: pct(after.m.ScriptDuration - before.m.ScriptDuration),
    layout_style_pct: pct((after.m.LayoutDuration + after.m.RecalcStyleDuration) - (before.m.LayoutDuration + before.m.RecalcStyleDuration)),
    live_frames_per_s: Number.isFinite(after.page.frames) ? +((after.page.frames - before.page.frames) / wall).toFixed(1) : null,
    live_late_frames_per_s: Number.isFinite(after.page.late) ? +((after.page.late - before.page.late) / wall).toFixed(1) : null,
    live_redraws_per_s: Number.isFinite(after.page.redraws) ? +((after.page.redraws - before.page.redraws) / wall).toFixed(1) : null,
    server_cpu_pct: server ? pct(after.server - before.server) : null,
    profile_self_pct: hot,
    rig: state ? { state: state.state, overruns: state.counters?.overruns, dropped_telemetry: state.counters?.dropped_telemetry } : null,
  }, null, 1));
} finally {
  if (load) load.stop();
  if (chromium) await chromium.close();
  if (server) await server.stop();
}
