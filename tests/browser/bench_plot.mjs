// Plot throughput in headless Debian Chromium (software rendering, --disable-gpu): 24 channels at the
// dashboard rate (2 kHz) into a 10 s ring, drawn as three uPlot rolling plots of 8 channels (2 s
// window, min/max-decimated per pixel column) plus two orbit canvases, for 5 s of wall time.
// Reports frames per second and the per-frame cost of decimation + setData. A measurement, not a
// test: run by hand (`node tests/browser/bench_plot.mjs`); numbers go to docs/ui.md.
// The web/ files are served to the page from disk through a Playwright route; no server is involved.
import { createRequire } from 'node:module';
import { readFileSync, mkdtempSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { dirname, join, resolve, extname } from 'node:path';
import { fileURLToPath } from 'node:url';

const here = dirname(fileURLToPath(import.meta.url));
const repo = resolve(here, '..', '..');
const require = createRequire(join(repo, 'web', 'package.json'));
const { chromium } = require('playwright-core');
const types = { '.js': 'text/javascript', '.css': 'text/css', '.html': 'text/html' };
const userData = mkdtempSync(join(tmpdir(), 'bc-chromium-bench-'));
const browser = await chromium.launchPersistentContext(userData, {
  executablePath: '/usr/bin/chromium', headless: true, viewport: { width: 1400, height: 1000 },
  args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-background-networking', '--disable-component-update', '--disable-sync', '--no-first-run'],
});
try {
  const page = await browser.newPage();
  const errors = [];
  page.on('pageerror', (e) => errors.push(e.message));
  page.on('console', (m) => { if (m.type() === 'error') errors.push(m.text()); });
  await page.route('http://bench.local/**', (route) => {
    const path = new URL(route.request().url()).pathname;
    if (path === '/') return route.fulfill({ contentType: 'text/html', body: '<!doctype html><link rel="stylesheet" href="/vendor/uPlot.min.css"><link rel="stylesheet" href="/css/app.css"><main id="main" style="width:1350px"></main>' });
    try { return route.fulfill({ contentType: types[extname(path)] || 'application/octet-stream', body: readFileSync(join(repo, 'web', path)) }); }
    catch { return route.fulfill({ status: 404, body: '' }); }
  });
  await page.goto('http://bench.local/');
  const result = await page.evaluate(async () => {
    const { RollingBuffer, rollingPlot, orbitPlot, decimateWindow } = await import('/js/plots.js');
    const main = document.getElementById('main');
    const names = Array.from({ length: 24 }, (_, i) => `ch${i}`);
    const buf = new RollingBuffer(names, 2000 * 10);
    const plots = [0, 1, 2].map(g => rollingPlot({ title: `group ${g}`, unit: 'u', buffer: buf, initialWindow: 2,
      channels: names.slice(8 * g, 8 * g + 8).map(n => ({ name: n, label: n, scale: 1 })) }));
    plots.forEach(p => main.append(p.node));
    const rings = [{ radius_um: 300, label: 'b', color: '#fff' }];
    const orbits = [orbitPlot({ title: 'D', limit_um: 345, rings }), orbitPlot({ title: 'ND', limit_um: 345, rings })];
    orbits.forEach(o => main.append(o.node));
    // 2 kHz producer: a 40-sample block every 20 ms, as the stream delivers it.
    let t = 0;
    const block = () => {
      const m = 40, cols = names.map(() => new Float32Array(m));
      for (let s = 0; s < m; s++) for (let c = 0; c < 24; c++) cols[c][s] = Math.sin(2 * Math.PI * (5 + c) * (t + s / 2000)) + 0.1 * Math.random();
      buf.push({ names, t0_s: t, period_s: 1 / 2000, m, columns: cols });
      t += m / 2000;
    };
    for (let i = 0; i < 500; i++) block();   // fill the 10 s ring
    const producer = setInterval(block, 20);
    const frames = [];
    await new Promise((done) => {
      const start = performance.now();
      const tick = (now) => {
        frames.push(now);
        const xs = [], ys = [];
        buf.forEach(buf.latestTime() - 0.1, buf.latestTime(), (i) => { xs.push(buf.v[0][i] * 100); ys.push(buf.v[1][i] * 100); });
        orbits.forEach(o => o.draw(xs, ys));
        if (now - start < 5000) requestAnimationFrame(tick); else done();
      };
      requestAnimationFrame(tick);
    });
    clearInterval(producer);
    // Cost of one redraw of one 8-channel plot: decimation of 2 s (4000 samples × 8) + setData.
    const p = plots[0];
    const reps = 50;
    const t0 = performance.now();
    for (let i = 0; i < reps; i++) {
      const te = buf.latestTime();
      decimateWindow(buf, names.slice(0, 8), te - 2, te, 1200, 1);
    }
    const decimateMs = (performance.now() - t0) / reps;
    const gaps = frames.slice(1).map((f, i) => f - frames[i]).sort((a, b) => a - b);
    plots.forEach(q => q.destroy());
    return { frames: frames.length, fps: (frames.length - 1) / ((frames[frames.length - 1] - frames[0]) / 1000),
      p50_ms: gaps[Math.floor(gaps.length / 2)], p99_ms: gaps[Math.floor(gaps.length * 0.99)], decimate_8ch_2s_ms: decimateMs };
  });
  console.log(JSON.stringify({ channels: 24, rate_hz: 2000, window_s: 2, ...result, errors }, null, 1));
} finally {
  await browser.close();
  rmSync(userData, { recursive: true, force: true });
}
