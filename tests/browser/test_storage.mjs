// Storage in the UI: bc-server on the twin with a 2 MB sample budget records lift-ups until the
// oldest is evicted into its summary. With the runs page open all along (it reloads only on the
// stream's `storage` events), the evicted run's row must turn "evicted" and the top bar must show
// use / budget; the evicted run's page says so and still plots, from its summary; Pin and Unpin on a
// run page are reflected there, in the API and (after an API pin, through the stream) in the runs
// list; a viewer's Pin is disabled with the reason. With every run pinned, a recording that stops at
// the budget shows in the top bar as failed writes do, and on its run page.
// Exit 77 (CTest SKIP) when the server binary does not exist yet.
import { join } from 'node:path';
import { startServerOrSkip, api, waitRig, activateLqr, tripCause } from './server_harness.mjs';
import { repo, launchChromium, watchedPage, signIn, go } from './chromium_harness.mjs';

const bin = process.env.BC_SERVER_BIN || join(repo, 'build', 'release', 'server', 'bc-server');
const BUDGET = 2_000_000;
const t0 = Date.now();
const log = (msg) => console.log(`[${((Date.now() - t0) / 1000).toFixed(1)} s] ${msg}`);

async function must(promise, what) {
  const a = await promise;
  if (a.status >= 300) throw new Error(`${what}: ${a.status} ${a.text}`);
  return a.json;
}
async function until(what, fn, ms = 30000) {
  const end = Date.now() + ms;
  for (;;) {
    const v = await fn();
    if (v) return v;
    if (Date.now() > end) throw new Error(`timed out after ${ms} ms waiting for ${what}`);
    await new Promise(r => setTimeout(r, 100));
  }
}
const storageNow = (server) => must(api(server, 'viewer', 'GET', '/api/storage'), 'GET /api/storage');
const runNow = (server, id) => must(api(server, 'viewer', 'GET', `/api/runs/${id}`), `GET /api/runs/${id}`);
const rowSamples = (page, id) => page.evaluate((i) => document.querySelector(`#runs-table tr[data-id="${i}"] td.samples`)?.dataset.samples ?? null, id);
const rowPinned = (page, id) => page.evaluate((i) => !!document.querySelector(`#runs-table tr[data-id="${i}"] .pinned`), id);

let server = null, chromium = null, op = null;
const errors = [];
let role = 'operator';
try {
  server = await startServerOrSkip({ repo, bin, log: !!process.env.BC_E2E_SERVER_LOG,
    settings: { storage: { budget_bytes: BUDGET, free_floor_bytes: 0 } } });
  chromium = await launchChromium();
  op = await watchedPage(chromium.context, errors, () => role);
  await signIn(op, server.url, server.tokens.operator);
  const gainset = await activateLqr(server);
  await op.waitForFunction(() => /\/ 2\.00 MB/.test(document.querySelector('#storage-use').textContent));
  await go(op, '#/runs', '#runs-table');

  // Lift-ups (through the API: the subject here is what the UI shows of storage) until one evicts.
  const lifts = [];
  let status = await storageNow(server);
  let evicted = null;   // the first lift-up run evicted
  for (let cycle = 1; evicted === null; cycle++) {
    if (cycle > 8) throw new Error(`no eviction after 8 lift-ups (${JSON.stringify(status)})`);
    const lift = await must(api(server, 'operator', 'POST', '/api/rig/liftup', { gainset_id: gainset, profile: 'ramp', ramp_s: 0.2 }), `lift-up ${cycle}`);
    lifts.push(lift.run_id);
    const up = await waitRig(server, ['levitating'], 30000);
    await until('0.8 s of rig time levitating', async () => (await waitRig(server, ['levitating'], 1000)).time_s - up.time_s >= 0.8, 30000);
    await must(api(server, 'operator', 'POST', '/api/rig/land', {}), `land ${cycle}`);
    await waitRig(server, ['landed', 'idle'], 30000);
    await until(`run ${lift.run_id} to end`, async () => (await runNow(server, lift.run_id)).status !== 'running');
    status = await storageNow(server);
    log(`lift-up ${cycle}: run ${lift.run_id}, used ${status.used_bytes} of ${status.budget_bytes} B, ${status.evicted_runs} run(s) evicted`);
    for (const id of lifts) if (evicted === null && (await runNow(server, id)).samples === 'summary') evicted = id;
  }
  const evictions = (await must(api(server, 'viewer', 'GET', '/api/events?kind=storage&page_size=100'), 'events')).events
    .filter(e => e.details && e.details.action === 'samples_evicted' && e.run_id === evicted);
  if (evictions.length !== 1) throw new Error(`run ${evicted} is evicted with ${evictions.length} samples_evicted events`);
  const kept = lifts[lifts.length - 1];

  // The runs page was loaded before any run existed: only the stream's storage events reload it.
  await until(`run ${evicted}'s row to show evicted`, async () => (await rowSamples(op, evicted)) === 'evicted', 20000);
  await until(`run ${kept}'s row to show full`, async () => (await rowSamples(op, kept)) === 'full', 20000);
  const top = await until('the top bar to show use / budget', async () => {
    const t = await op.textContent('#storage-use');
    return /^storage [\d.]+ (B|kB|MB) \/ 2\.00 MB \(\d+ %\)$/.test(t) ? t : null;
  }, 10000);
  log(`runs list: #${evicted} evicted, #${kept} full; top bar "${top}"`);

  // The evicted run's page: evicted, plotted from its summary.
  await go(op, `#/runs/${evicted}`, '#run-samples-state');
  if ((await op.getAttribute('#run-samples-state', 'data-samples')) !== 'evicted') throw new Error(`run ${evicted}'s page: "${await op.textContent('#run-samples-state')}"`);
  await op.waitForSelector('#run-evicted');
  await op.waitForSelector('#run-figures .uplot', { timeout: 20000 });
  const source = await op.getAttribute('#run-points', 'data-source');
  if (source !== 'summary') throw new Error(`run ${evicted} plotted from "${source}", not its summary`);
  const points = await op.textContent('#run-points');
  if (!/summary/.test(points)) throw new Error(`run ${evicted}'s plot note does not say it is the summary: "${points}"`);
  if (!(await op.isDisabled('#run-pin'))) throw new Error('Pin is enabled on an evicted run');
  log(`run #${evicted}: ${points}`);

  // Pin and unpin a kept run from its page.
  await go(op, `#/runs/${kept}`, '#run-samples-state');
  await op.waitForFunction(() => !document.querySelector('#run-pin').disabled);
  await op.click('#run-pin');
  await op.waitForSelector('#run-pinned[data-pinned="true"]');
  if (!(await runNow(server, kept)).pinned) throw new Error(`run ${kept}: the page says pinned, the API does not`);
  if (!(await op.isDisabled('#run-pin')) || (await op.isDisabled('#run-unpin'))) throw new Error('pinned: Pin should be disabled, Unpin enabled');
  await op.click('#run-unpin');
  await op.waitForSelector('#run-pinned[data-pinned="false"]');
  if ((await runNow(server, kept)).pinned) throw new Error(`run ${kept}: the page says unpinned, the API does not`);
  log(`run #${kept}: pinned and unpinned from its page`);

  // A pin made elsewhere reaches the open runs list through the stream.
  await go(op, '#/runs', `#runs-table tr[data-id="${kept}"]`);
  if (await rowPinned(op, kept)) throw new Error(`run ${kept}'s row shows pinned after the unpin`);
  await must(api(server, 'operator', 'POST', `/api/runs/${kept}/pin`, {}), 'pin');
  await until(`run ${kept}'s row to show pinned`, () => rowPinned(op, kept), 10000);
  await must(api(server, 'operator', 'DELETE', `/api/runs/${kept}/pin`), 'unpin');
  await until(`run ${kept}'s row to show unpinned`, async () => !(await rowPinned(op, kept)), 10000);
  log('API pin and unpin shown in the open runs list');

  // A viewer sees the state; Pin and Unpin are disabled with the reason.
  role = 'viewer';
  const viewer = await watchedPage(chromium.context, errors, () => 'viewer');   // its own sessionStorage
  await signIn(viewer, server.url, server.tokens.viewer);
  await go(viewer, `#/runs/${kept}`, '#run-samples-state');
  await viewer.waitForFunction(() => document.querySelector('#run-pin').disabled && /viewer/.test(document.querySelector('#run-pin').parentElement.querySelector('.why').textContent));
  if (!(await viewer.isDisabled('#run-unpin'))) throw new Error('viewer: Unpin enabled');
  await viewer.close();

  // Everything pinned, nothing is evictable: the next recording stops at the budget, and the top
  // bar shows it as it shows failed writes; the run's page says where its samples end.
  role = 'operator';
  for (const r of (await must(api(server, 'viewer', 'GET', '/api/runs?page_size=1000'), 'runs')).runs) {
    if (r.samples === 'full' && r.sample_bytes > 0 && !r.pinned) await must(api(server, 'operator', 'POST', `/api/runs/${r.id}/pin`, {}), `pin ${r.id}`);
  }
  const full = await must(api(server, 'operator', 'POST', '/api/rig/liftup', { gainset_id: gainset, profile: 'ramp', ramp_s: 0.2 }), 'lift-up with nothing evictable');
  await until(`the recording of run ${full.run_id} to stop at the budget`, async () => (await waitRig(server, ['lifting', 'levitating'], 1000)).recorder?.recording_stopped, 60000);
  await op.waitForFunction(() => { const n = document.querySelector('#rig-storage'); return !n.hidden && /recording stopped/.test(n.textContent) && /budget/.test(n.title); });
  const mark = await op.textContent('#rig-storage');
  await must(api(server, 'operator', 'POST', '/api/rig/land', {}), 'land');
  await waitRig(server, ['landed', 'idle'], 30000);
  await until(`run ${full.run_id} to end`, async () => (await runNow(server, full.run_id)).status !== 'running');
  await go(op, `#/runs/${full.run_id}`, '#run-recording-stopped');
  log(`recording of run #${full.run_id} stopped: top bar "${mark}", its page says so`);

  const s = await waitRig(server, ['landed', 'idle'], 1000).catch(async (e) => { throw new Error(`${e.message}${tripCause(await api(server, 'viewer', 'GET', '/api/rig/state').then(r => r.json))}`); });
  if (errors.length) throw new Error(`browser errors: ${errors.join('; ')}`);
  log(`PASS (rig ${s.state})`);
} catch (e) {
  console.error(`FAIL: ${e.stack || e.message}`);
  if (op) console.error(`top bar: "${await op.textContent('#storage-use').catch(() => '?')}"`);
  if (errors.length) console.error(`browser errors: ${errors.join('; ')}`);
  if (server) console.error(`--- server output (tail) ---\n${server.output().slice(-2000)}`);
  process.exitCode = 1;
} finally {
  if (chromium) await chromium.close();
  if (server) await server.stop().catch((e) => { console.error(e.message); process.exitCode = 1; });
}
