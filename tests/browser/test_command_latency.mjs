// On a busy machine a rig command leaves the browser at once. While one busy process per core loads
// the machine (tests/browser/cpu_load_harness.mjs, the way a parallel compile does) and the dashboard's live
// view runs, the operator clicks Lift up, Land, Lift up and TRIP; for each, the time from the click
// (the input event's timestamp, taken when the browser received it, so time the event waited for the
// page's main thread counts) to the page's fetch() of the command (Resource Timing startTime) must
// be at most 200 ms: that is the UI's part. The time until Chromium's network process sends the
// request (requestStart) is printed, not asserted: it is the browser's scheduling, once 238 ms in
// the clean-clone CI run at load 8 with fetch() called 1.6 ms after the click.
// Exit 77 (CTest SKIP) when the server binary does not exist yet.
import { join } from 'node:path';
import { cpus, loadavg } from 'node:os';
import { startServerOrSkip, waitRig, activateLqr } from './server_harness.mjs';
import { repo, launchChromium, watchedPage, signIn, go } from './chromium_harness.mjs';
import { cpuLoad } from './cpu_load_harness.mjs';

const bin = process.env.BC_SERVER_BIN || join(repo, 'build', 'release', 'server', 'bc-server');
const LIMIT_MS = 200;
const t0 = Date.now();
const log = (msg) => console.log(`[${((Date.now() - t0) / 1000).toFixed(1)} s] ${msg}`);

let server = null, chromium = null, load = null;
const errors = [];
try {
  server = await startServerOrSkip({ repo, bin, log: !!process.env.BC_E2E_SERVER_LOG });
  chromium = await launchChromium();
  const page = await watchedPage(chromium.context, errors);
  // Every click's input timestamp, by the clicked button's id (capture phase: before any handler).
  await page.addInitScript(() => {
    performance.setResourceTimingBufferSize(100000);   // the 1 s polls would fill the default 250
    window.__clicks = [];
    document.addEventListener('click', (e) => { const b = e.target.closest('button'); if (b) window.__clicks.push({ id: b.id, t: e.timeStamp, handled: performance.now() }); }, true);
  });
  await signIn(page, server.url, server.tokens.operator);
  await page.click('#take-control');
  await page.waitForSelector('#release-control');
  await activateLqr(server);
  await go(page, '#/dashboard', '#orbit-d');
  await page.selectOption('#liftup-profile', 'ramp');
  await page.fill('#liftup-ramp-s', '0.2');
  await page.waitForFunction(() => Number(document.querySelector('#orbit-d').dataset.points || 0) > 10);

  load = cpuLoad(cpus().length);
  await page.waitForTimeout(2000);   // let the load settle in
  log(`${cpus().length} busy processes started; load average ${loadavg()[0].toFixed(2)}`);

  const measured = [];
  /** Clicks `sel` and returns ms from the click's input timestamp to the POST `path` being sent. */
  async function clickToRequest(sel, path, then) {
    await page.waitForFunction((s) => !document.querySelector(s).disabled, sel);
    const before = await page.evaluate(() => window.__clicks.length);
    await page.click(sel);
    await waitRig(server, [then], 20000);
    // A resource entry appears once the answer has been read: wait for it.
    const r = await page.waitForFunction(({ before, path }) => {
      const click = window.__clicks.slice(before).find(c => c.id);
      if (!click) return false;
      const req = performance.getEntriesByType('resource').filter(e => new URL(e.name).pathname === path && e.startTime >= click.t);
      return req.length ? { id: click.id, dispatch_ms: click.handled - click.t, fetch_ms: req[0].startTime - click.t, sent_ms: (req[0].requestStart || req[0].startTime) - click.t } : false;
    }, { before, path }, { timeout: 10000 }).then(h => h.jsonValue()).catch(() => ({ missing: true }));
    if (r.missing) throw new Error(`no request to ${path} after the click on ${sel}`);
    measured.push({ command: path, ...r });
    log(`${sel}: click dispatched to the page ${r.dispatch_ms.toFixed(1)} ms, fetch() called ${r.fetch_ms.toFixed(1)} ms, request sent ${r.sent_ms.toFixed(1)} ms after the click (rig now ${then})`);
  }
  await clickToRequest('#btn-liftup', '/api/rig/liftup', 'levitating');
  await page.waitForTimeout(1500);
  await clickToRequest('#btn-land', '/api/rig/land', 'landed');
  await page.waitForTimeout(1500);
  await clickToRequest('#btn-liftup', '/api/rig/liftup', 'levitating');
  await page.waitForTimeout(1500);
  await clickToRequest('#trip', '/api/rig/trip', 'tripped');
  log(`load average ${loadavg()[0].toFixed(2)} at the end`);
  const slow = measured.filter(m => !(m.fetch_ms <= LIMIT_MS));
  if (slow.length) throw new Error(`click to fetch() above ${LIMIT_MS} ms: ${JSON.stringify(slow)}`);
  if (errors.length) throw new Error(`browser errors: ${errors.join('; ')}`);
  log(`PASS: click to fetch() max ${Math.max(...measured.map(m => m.fetch_ms)).toFixed(1)} ms, to request sent max ${Math.max(...measured.map(m => m.sent_ms)).toFixed(1)} ms over ${measured.length} commands`);
} catch (e) {
  console.error(`FAIL: ${e.stack || e.message}`);
  if (server) console.error(`--- server output (tail) ---\n${server.output().slice(-2000)}`);
  process.exitCode = 1;
} finally {
  if (load) load.stop();
  if (chromium) await chromium.close();
  if (server) await server.stop().catch((e) => { console.error(e.message); process.exitCode = 1; });
}
