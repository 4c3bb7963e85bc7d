// End-to-end test of the browser UI in headless Debian Chromium (playwright-core, no downloaded
// browser) against a real bc-server process on the digital twin:
//   operator: sign in → take control → step I → design LQR → simulated lift-up → activate →
//             lift up the twin and see the orbit update with live data → step VI: a short
//             identification (live Bode, progress), its FRF exports and stored run, retune →
//             activate the retuned gain set (the rig reports it, the rotor stays up) → a second
//             short identification on it, compared with the first as run B (both traces drawn) →
//             rotation at 300 r/min for 5 turns → TRIP → open the stored run
//   viewer:   sign in → every control disabled, with the reason shown.
// Fails on any browser console error or page error. Screenshots go to tests/browser/artifacts/.
// Exit 77 (CTest SKIP) when the server binary does not exist yet; 1 under BC_REQUIRE_ALL_TESTS=1.
import { mkdirSync, readFileSync } from 'node:fs';
import { dirname, join } from 'node:path';
import { fileURLToPath } from 'node:url';
import { startServerOrSkip, api, rigState, tripCause, waitRig as waitRigState } from './server_harness.mjs';
import { repo, launchChromium, watchedPage, signIn, go } from './chromium_harness.mjs';

const here = dirname(fileURLToPath(import.meta.url));
const artifacts = join(here, 'artifacts');
mkdirSync(artifacts, { recursive: true });
const bin = process.env.BC_SERVER_BIN || join(repo, 'build', 'release', 'server', 'bc-server');

const consoleErrors = [];
let step = 'start';
const t0 = Date.now();
function log(msg) { console.log(`[${((Date.now() - t0) / 1000).toFixed(1)} s] ${msg}`); }
function check(cond, what) { if (!cond) throw new Error(`${step}: ${what}`); }

const newPage = (context, label) => watchedPage(context, consoleErrors, () => `${label} at ${step}`);
async function shot(page, name) { await page.screenshot({ path: join(artifacts, `${name}.png`), fullPage: true, timeout: 60000 }); log(`screenshot ${name}.png`); }
/** The orbit canvas's last drawn point "x,y" (µm) and point count, set by the UI on every draw. */
async function orbitState(page, id) {
  return page.$eval(id, (c) => ({ points: Number(c.dataset.points || 0), last: c.dataset.last || '' }));
}
/** The rig state and, after a trip, its cause and the loop's timing counters (for failure messages). */
async function tripText() {
  const st = await rigStateVia(server);
  return `rig ${st.state}${tripCause(st)}`;
}
/** Waits until an operator button is enabled; on timeout the error names the reason the UI shows. */
async function waitEnabled(page, sel, ms = 30000) {
  try { await page.waitForFunction((s) => !document.querySelector(s).disabled, sel, { timeout: ms }); }
  catch { throw new Error(`${step}: ${sel} stayed disabled: "${await page.$eval(sel, (b) => b.parentElement.querySelector('.why')?.textContent || '')}" (${await tripText()})`); }
}
/** The step VI page's run status once it has ended: failed/aborted at once (to fail fast with the
 *  reason), finished/completed once the ISO 14839-3 zone of the stored estimate is shown. */
async function identificationEnd(page) {
  return page.waitForFunction(() => {
    const s = document.querySelector('#ident-progress').dataset.status;
    if (s === 'failed' || s === 'aborted') return s;
    return ['finished', 'completed'].includes(s) && document.querySelector('#iso3-zone') ? s : false;
  }, null, { timeout: 120000 }).then(h => h.jsonValue());
}
const rigStateVia = rigState;
async function waitRig(server, states, ms = 20000) {
  try { return await waitRigState(server, states, ms); } catch (e) { throw new Error(`${step}: ${e.message}`); }
}

let server = null;
let chromium = null, browser = null;
try {
  server = await startServerOrSkip({ repo, bin, log: !!process.env.BC_E2E_SERVER_LOG });
  log(`bc-server at ${server.url}`);
  chromium = await launchChromium({ acceptDownloads: true });
  browser = chromium.context;

  // ---------------- operator ----------------
  step = 'operator sign-in';
  const op = await newPage(browser, 'operator');
  await op.goto(server.url + '/');
  await op.waitForSelector('#login:not([hidden])');
  await shot(op, '00-login');
  await signIn(op, server.url, server.tokens.operator);
  check((await op.textContent('#session-role')).includes('operator'), 'role shown as operator');
  step = 'take control';
  await op.click('#take-control');
  await op.waitForSelector('#release-control');
  await shot(op, '01-dashboard-landed');

  step = 'step I model';
  await go(op, '#/step/1', '#open-loop-poles tbody tr');
  const poles = await op.$$eval('#open-loop-poles tbody tr', (rows) => rows.map(r => Number(r.children[0].textContent)));
  check(poles.some(p => p > 100), `an unstable open-loop pole is listed (got ${poles.join(', ')})`);
  await shot(op, '02-step1-model');

  step = 'step II design LQR';
  await go(op, '#/step/2', '#btn-design-lqr');
  await op.fill('#lqr-mn', '25');
  await op.fill('#lqr-umax', '2');
  await op.click('#btn-design-lqr');
  await op.waitForSelector('#design-result #gainset-stable', { timeout: 60000 });
  check((await op.textContent('#gainset-stable')).trim() === 'yes', 'LQR design is stable');
  const gainsetId = Number((await op.textContent('#design-result h2')).match(/#(\d+)/)[1]);
  log(`designed gain set #${gainsetId}`);
  await shot(op, '03-step2-lqr');
  step = "step II paper's initial pole choice";
  await op.click('#btn-paper-poles');
  await op.waitForFunction(() => document.querySelector('#pp-poles').value.trim() !== '', null, { timeout: 60000 });
  const paperPoles = (await op.inputValue('#pp-poles')).trim().split('\n').map(Number);
  // The paper, section 6: every pole at z = exp(−√(K_x/m)·T_s) = 0.98806 (16-fold).
  check(paperPoles.length === 16 && paperPoles.every(z => Math.abs(z - 0.98806) < 5e-5), `16 poles at 0.98806 (got ${paperPoles.join(', ')})`);
  await op.waitForFunction(() => document.querySelector('#design-result h2').textContent.includes("paper's initial choice"));
  await shot(op, '03b-step2-pole-placement');

  step = 'step IV simulated lift-up';
  await go(op, `#/step/4?gainset=${gainsetId}`, '#btn-simulate');
  await op.click('#btn-simulate');
  await op.waitForSelector('#metrics-overall', { timeout: 120000 });
  const simPass = (await op.textContent('#metrics-overall')).trim();
  log(`simulation overall: ${simPass}`);
  check(simPass === 'PASS', `simulated lift-up passes (got ${simPass})`);
  {
    // metrics.requirements fills the limit column: each requirement row has a limit and a verdict.
    const req = await op.$$eval('#metrics tr[data-requirement="yes"]', (rows) => rows.map(r => [...r.children].map(c => c.textContent)));
    log(`step IV requirement rows: ${req.length} (e.g. ${JSON.stringify(req[0] || [])})`);
    check(req.length >= 10 && req.every(r => r[2] !== '—' && /PASS|FAIL/.test(r[3])), `requirement rows with limit and verdict (${JSON.stringify(req)})`);
  }
  await op.waitForSelector('#sim-pos-d .uplot');
  await shot(op, '04-step4-simulation');

  step = 'activate gain set';
  await go(op, `#/gainsets/${gainsetId}`, '#btn-activate');
  if (!(await op.isDisabled('#btn-activate'))) {
    await op.click('#btn-activate');
    await op.waitForFunction((id) => document.querySelector('#rig-gainset').textContent === `#${id}`, gainsetId);
  }
  await shot(op, '05-gainsets');

  step = 'step V lift-up';
  await go(op, '#/step/5', '#btn-liftup');
  {
    // The twin must be landed to lift; say plainly why not if it is not (e.g. an overrun trip of the
    // wall-clock loop on a loaded machine).
    const s = await rigStateVia(server);
    check(s.state === 'landed', `rig must be landed before lift-up, is ${s.state}` +
      tripCause(s));
  }
  await op.waitForSelector(`#liftup-gainset option[value="${gainsetId}"]`, { state: 'attached' });
  check(await op.inputValue('#liftup-gainset') === String(gainsetId), 'step V preselects the active (LQR) gain set');
  // Ramp the reference off the backup bearings over 0.2 s, as the REST automation script does.
  await op.selectOption('#liftup-profile', 'ramp');
  await op.fill('#liftup-ramp-s', '0.2');
  await op.waitForFunction(() => !document.querySelector('#btn-liftup').disabled);
  await op.click('#btn-liftup');
  const afterLift = await waitRig(server, ['lifting', 'levitating', 'tripped'], 5000);
  check(afterLift.state !== 'landed', `lift-up accepted: the rig left landed (${afterLift.state})`);
  // Live data: the orbit must be redrawn from the stream with changing samples.
  await op.waitForFunction(() => Number(document.querySelector('#orbit-d').dataset.points || 0) > 10);
  const a = await orbitState(op, '#orbit-d');
  await op.waitForTimeout(500);
  const b = await orbitState(op, '#orbit-d');
  log(`orbit D: ${a.points} pts last ${a.last} → ${b.points} pts last ${b.last}`);
  check(a.last !== b.last, 'orbit plot updates with live data');
  await waitRig(server, ['levitating'], 20000);
  {
  await op.waitForFunction(() => document.querySelector('#rig-state').textContent === 'levitating');
  // The stream may lag the rig state by a moment on a loaded machine: wait for the drawn orbit to
  // reach the centre rather than judging one frame.
  const t0 = Date.now();
  const centred = await op.waitForFunction(() => {
    const [x, y] = (document.querySelector('#orbit-d').dataset.last || 'NaN,NaN').split(',').map(Number);
    return Math.hypot(x, y) < 90 ? Math.hypot(x, y) : false;
  }, null, { timeout: 15000 }).then(h => h.jsonValue()).catch(() => NaN);
  log(`orbit D reached the centre ${Date.now() - t0} ms after the first check (|r| = ${Number(centred).toFixed(1)} µm)`);
  check(centred < 90, `levitated rotor inside zone A on the live orbit (|r| = ${Number(centred).toFixed(1)} µm)`);
  await shot(op, '06-step5-levitating');
  await go(op, '#/dashboard', '#orbit-nd');
  await op.waitForFunction(() => Number(document.querySelector('#orbit-nd').dataset.points || 0) > 10);
  await op.waitForTimeout(300);
  await shot(op, '07-dashboard-levitating');
  }

  // ---------------- step VI: a short identification, its FRF, retune, rotation ----------------
  step = 'step VI identification';
  await go(op, '#/step/6', '#btn-ident-start');
  {
    const s = await rigStateVia(server);
    check(s.state === 'levitating', `rig must still levitate for step VI, is ${s.state}` +
      tripCause(s));
  }
  await waitEnabled(op, '#btn-ident-start');
  // Short plan: the four radial inputs (G needs all four), 4 log points over 100–750 Hz plus three at
  // the bending mode, so the run takes seconds and the retune has the mode in band. The abort
  // envelope at the drive's 10 A: near the 600 Hz bending mode the rigid LQR's demand can pass the
  // 8 A default (tests/integration/server/test_identification_api.py saw 1 run in 4 abort there).
  const fillShortPlan = async () => {
    await op.fill('#ident-fmin', '100');
    await op.fill('#ident-fmax', '750');
    await op.fill('#ident-points', '4');
    await op.fill('#ident-extra', '590, 600, 610');
    await op.fill('#ident-current-limit', '10');
  };
  check(await op.getAttribute('#ident-current-limit', 'placeholder') === '8' && await op.getAttribute('#ident-displacement-limit', 'placeholder') === '60',
    `abort envelope placeholders from the OpenAPI example (${await op.getAttribute('#ident-current-limit', 'placeholder')} A, ${await op.getAttribute('#ident-displacement-limit', 'placeholder')} µm)`);
  await fillShortPlan();
  await waitEnabled(op, '#btn-ident-start');   // a trip meanwhile is named, not a bare click timeout
  await op.click('#btn-ident-start');
  await op.waitForFunction(() => document.querySelector('#ident-progress').dataset.status === 'running', null, { timeout: 10000 });
  const identRun = Number((await op.textContent('#ident-progress-text')).match(/#(\d+)/)[1]);
  // Live: the Bode plot gets points from ident_point messages and the progress bar moves.
  const livePoints = await op.waitForFunction(() => ['failed', 'aborted'].includes(document.querySelector('#ident-progress').dataset.status) ? 'stopped'
    : Number(document.querySelector('.bode').dataset.points || 0) >= 2, null, { timeout: 30000 }).then(h => h.jsonValue());
  if (livePoints === 'stopped') check(false, `identification stopped early: ${await op.textContent('#ident-progress-text')}; ${await tripText()}`);
  const live = await op.$eval('#ident-progress', (n) => ({ f: Number(n.dataset.fraction), text: n.textContent }));
  log(`identification #${identRun} live: ${live.text}`);
  await shot(op, '13-step6-live');
  const done = await identificationEnd(op);
  const finalFraction = Number(await op.$eval('#ident-progress', (n) => n.dataset.fraction));
  if (done !== 'finished' && done !== 'completed') {
    check(false, `identification finished (status ${done}: ${await op.textContent('#ident-progress-text')}; ${await tripText()})`);
  }
  check(live.f > 0 || finalFraction > live.f, `progress bar moved (live ${live.f}, final ${finalFraction})`);
  const iso3 = (await op.textContent('#iso3-zone')).trim();
  const iso2 = (await op.textContent('#iso2-zone')).trim();
  log(`identification: ${await op.textContent('#ident-progress-text')}; mode ${await op.textContent('#ident-mode')}; ISO 14839-3 zone ${iso3}, ISO 14839-2 zone ${iso2}`);
  // The twin under the step II LQR: peak |S| 2.59 at 195.6 Hz (docs/ui.md "Measured"), inside zone A
  // (A/B at 3); its levitated orbit about 1 µm against the A/B ring at 90 µm.
  check(iso3 === 'A' && iso2 === 'A', `ISO 14839-3 and 14839-2 zone A for the twin under the step II LQR (got "${iso3}", "${iso2}")`);
  {
    // The zone shown is the one the shown peak and limits give (the page shows the server's figures).
    const peak = Number(await op.$eval('#iso3-table tr:last-child td.num', (n) => n.textContent));
    const limits = (await op.textContent('#iso3')).match(/A\/B ([\d.]+) · B\/C ([\d.]+) · C\/D ([\d.]+)/);
    check(limits && peak > 1 && peak < Number(limits[1]), `worst peak |S| ${peak} below the A/B limit ${limits && limits[1]}`);
  }
  await shot(op, '14-step6-result');
  step = 'FRF export';
  {
    const [csvDl] = await Promise.all([op.waitForEvent('download', { timeout: 30000 }), op.click('#btn-frf-csv')]);
    const head = readFileSync(await csvDl.path(), 'utf8').split('\n');
    check(/frequency_hz/.test(head[0]) && /G_re/.test(head[0]) && head.length > 16, `FRF CSV has its header and rows (${head[0]}, ${head.length} lines)`);
    const [matDl] = await Promise.all([op.waitForEvent('download', { timeout: 30000 }), op.click('#btn-frf-mat')]);
    const mat = readFileSync(await matDl.path());
    check(mat.subarray(0, 10).toString('latin1') === 'MATLAB 5.0', `.mat export is a MATLAB 5 file (starts "${mat.subarray(0, 10).toString('latin1')}")`);
  }
  step = 'stored identification run';
  await go(op, `#/runs/${identRun}`, '#run-open-frf');
  await op.click('#run-open-frf');
  await op.waitForFunction((id) => document.querySelector('#ident-run') && document.querySelector('#ident-run').value === String(id)
    && document.querySelector('#bode-quantity').value === 'G' && Number(document.querySelector('.bode').dataset.points || 0) > 0, identRun);
  await op.selectOption('#bode-output', 'y_ND');
  await op.selectOption('#bode-input', 'y_ND');
  await op.waitForTimeout(200);
  await shot(op, '15-step6-stored-frf');

  step = 'retune';
  await go(op, `#/retune?run=${identRun}`, '#btn-retune');
  check(await op.inputValue('#retune-run') === String(identRun), 'retune preselects the identification run');
  await op.click('#btn-retune');
  await op.waitForSelector('#retune-zone', { timeout: 120000 });
  const zone = (await op.textContent('#retune-zone')).trim();
  const stable = (await op.textContent('#retune-stable')).trim();
  const newGainset = await op.textContent('#btn-retune-activate');
  log(`retune: ${newGainset.trim()}, stable ${stable}, predicted ISO 14839-3 zone ${zone}, residual ${await op.textContent('#retune-residual')}`);
  // Retuned on the identified twin: stable, predicted peak |S| 2.12 (docs/ui.md "Measured"), zone A.
  check(zone === 'A' && stable === 'yes' && /#\d+/.test(newGainset), `retune shows a new stable gain set with predicted zone A (${newGainset}, stable "${stable}", zone "${zone}")`);
  await shot(op, '16-retune');

  step = 'activate the retuned gain set';
  {
    const retunedId = Number(newGainset.match(/#(\d+)/)[1]);
    await waitEnabled(op, '#btn-retune-activate');
    await op.click('#btn-retune-activate');
    const outcome = await op.waitForFunction(() => {
      const s = document.querySelector('#retune-activate-status').dataset.status;
      return ['active', 'refused', 'unconfirmed'].includes(s) ? s : false;
    }, null, { timeout: 15000 }).then(h => h.jsonValue());
    check(outcome === 'active', `retuned gain set #${retunedId} activated (${outcome}: ${await op.textContent('#retune-activate-status')}; ${await tripText()})`);
    await op.waitForFunction((id) => document.querySelector('#rig-gainset').textContent === `#${id}`, retunedId, { timeout: 10000 });
    // The rotor must stay up on the new gains: the rig's own word a second later.
    await op.waitForTimeout(1000);
    const s = await rigStateVia(server);
    check(s.active_gainset_id === retunedId && s.state === 'levitating',
      `the rig reports the retuned gain set #${retunedId} active and levitates (active #${s.active_gainset_id}, ${await tripText()})`);
    check(await op.isDisabled('#btn-retune-activate'), 'activate disabled once the set is active');
    const why = await op.$eval('#btn-retune-activate', (b) => b.parentElement.querySelector('.why').textContent);
    check(why.includes('already active'), `activate says why it is disabled ("${why}")`);
    log(`retuned gain set #${retunedId} active: ${await op.textContent('#retune-activate-status')}`);
    await shot(op, '16b-retune-activated');
  }

  step = 'step VI second identification (run B)';
  await go(op, '#/step/6', '#btn-ident-start');
  await fillShortPlan();
  await waitEnabled(op, '#btn-ident-start');
  await op.click('#btn-ident-start');
  await op.waitForFunction((first) => document.querySelector('#ident-progress').dataset.status === 'running'
    && !document.querySelector('#ident-progress-text').textContent.includes(`#${first} `), identRun, { timeout: 10000 });
  const identRun2 = Number((await op.textContent('#ident-progress-text')).match(/#(\d+)/)[1]);
  check(identRun2 !== identRun, `a second identification run (#${identRun2} after #${identRun})`);
  {
    // While it runs the server refuses gain-set switches (409): the activate button of another gain
    // set waits, saying why, instead of drawing the refusal. Checked while the server itself says
    // identifying (the run measures the levitation orbit first, for up to 3 s, before the rig enters
    // identifying), before and after the page is read.
    step = 'activate waits while identifying';
    await go(op, `#/gainsets/${gainsetId}`, '#btn-activate');
    await waitRig(server, ['identifying'], 20000);
    const why = await op.waitForFunction(() => {
      const b = document.querySelector('#btn-activate');
      const w = b.parentElement.querySelector('.why').textContent;
      return b.disabled && w.startsWith('rig is identifying') ? w : false;
    }, null, { timeout: 5000 }).then(h => h.jsonValue()).catch(() => null);
    const after = await rigStateVia(server);
    log(`gain set #${gainsetId} activate while run #${identRun2} identifies (rig ${after.state}): "${why}"`);
    check(why !== null, `activate of gain set #${gainsetId} disabled with the reason "rig is identifying" while the rig identifies (shows "${await op.$eval('#btn-activate', (b) => b.parentElement.querySelector('.why').textContent)}", disabled ${await op.isDisabled('#btn-activate')})`);
    check(after.state === 'identifying', `the rig still identified when the page was read (${await tripText()})`);
    await shot(op, '16c-activate-waits-identifying');
    step = 'step VI second identification (run B)';
    await go(op, '#/step/6', '#btn-ident-start');
    await op.waitForFunction((id) => document.querySelector('#ident-run').value === String(id), identRun2, { timeout: 10000 });
  }
  {
    const done2 = await identificationEnd(op);
    if (done2 !== 'finished' && done2 !== 'completed')
      check(false, `second identification finished (status ${done2}: ${await op.textContent('#ident-progress-text')}; ${await tripText()})`);
    check(await op.inputValue('#ident-run') === String(identRun2), 'the new run is run A');
    // Run B: the first identification (on the step II LQR), overlaid on run A (on the retuned set).
    await op.selectOption('#ident-compare', String(identRun));
    const slots = await op.waitForFunction(() => {
      const b = document.querySelector('.bode');
      const n = (b.dataset.slotPoints || '').split(',').map(Number);
      return n.length === 4 && n.every(k => k > 0) && document.querySelector('#bode-note').textContent.includes('compared with run') ? n : false;
    }, null, { timeout: 15000 }).then(h => h.jsonValue());
    const note = await op.textContent('#bode-note');
    log(`FRF overlay: run A #${identRun2}, run B #${identRun}; points per trace (A, A model, B, B model) ${slots.join(', ')}; ${note}`);
    check(note.includes(`compared with run #${identRun}`) && slots[0] === 7 && slots[2] === 7,
      `both runs' G traces drawn at their 7 frequencies (${slots.join(', ')}; "${note}")`);
    await op.selectOption('#bode-output', 'y_ND');
    await op.selectOption('#bode-input', 'y_ND');
    await op.waitForTimeout(200);
    await shot(op, '16d-step6-two-runs');
    // G is the plant, the same in both runs; the input sensitivity S_i shows the two controllers
    // (step II LQR in run B, the retuned set in run A) apart.
    await op.selectOption('#bode-quantity', 'S_i');
    const si = await op.waitForFunction(() => {
      const n = (document.querySelector('.bode').dataset.slotPoints || '').split(',').map(Number);
      return document.querySelector('#bode-note').textContent.startsWith('S_i') && n[0] > 0 && n[2] > 0 ? n : false;
    }, null, { timeout: 10000 }).then(h => h.jsonValue());
    log(`S_i overlay: points per trace ${si.join(', ')}`);
    await shot(op, '16e-step6-two-runs-si');
  }

  step = 'rotation';
  await go(op, '#/step/5', '#btn-rotate-300');
  await waitEnabled(op, '#btn-rotate-300');
  check(await op.getAttribute('#rotate-revolutions', 'placeholder') === '20', 'revolutions placeholder from the OpenAPI example');
  await op.fill('#rotate-revolutions', '5');
  await op.click('#btn-rotate-300');
  await op.waitForSelector('#rotation-metrics', { timeout: 30000 });
  await op.waitForSelector('#rotation-orbit-d', { timeout: 10000 });
  {
    const head = await op.textContent('#rotation-result p');
    const table = await op.$$eval('#rotation-metrics tbody tr', (rows) => rows.map(r => [...r.children].map(c => c.textContent).join(' ')));
    log(`rotation: ${head}; ${table.join('; ')}`);
    check(/rotation run #\d+ · completed/.test(head) && table.length === 2, `rotation run completed (${head}; ${await tripText()})`);
    const turns = await op.$eval('#rotation-turns', (n) => ({ requested: n.dataset.requested, recorded: n.dataset.recorded, text: n.textContent }));
    check(turns.requested === '5' && turns.recorded === '5', `5 of the 5 requested turns recorded (${turns.text})`);
    // 300 r/min on the twin: 1× amplitude about 0.1 µm, orbit 0-peak about 1.2 µm (docs/ui.md
    // "Measured") against the A/B ring at 90 µm.
    const zones = await op.$$eval('#rotation-metrics tbody tr .zone', (z) => z.map(n => n.textContent));
    check(zones.length === 2 && zones.every(z => z === 'A'), `rotation orbit in ISO 14839-2 zone A at both ends (${zones.join(', ')})`);
  }
  await shot(op, '17-step5-rotation');

  step = 'trip';
  await op.click('#trip');
  await waitRig(server, ['tripped'], 5000);
  await op.waitForFunction(() => document.querySelector('#rig-state').textContent === 'tripped');
  await op.waitForTimeout(400);
  await shot(op, '08-tripped');

  step = 'runs';
  await go(op, '#/runs', '#runs-table tbody tr');
  await shot(op, '09-runs');
  const runs = (await api(server, 'viewer', 'GET', '/api/runs?page_size=50')).json.runs;
  // The trip's own capture run (pre-trigger ring around the trip): bounded in size, so its full CSV
  // export stays quick; the open lift-up recording of a long levitation can be tens of MB.
  // The rotation run first (bounded: 5 turns; its viewer shows the 1× table and αβ currents), else the
  // trip's capture run.
  const stored = runs.find(r => r.kind === 'rotation' && r.status === 'completed') || runs.find(r => r.kind === 'trip') || runs.find(r => r.kind === 'liftup') || runs[0];
  check(stored, 'a stored run exists');
  await op.click(`#runs-table tbody tr[data-id="${stored.id}"]`);
  await op.waitForSelector('#run-figures .uplot', { timeout: 20000 });
  const pointsNote = await op.textContent('#run-points');
  const inRange = Number((pointsNote.match(/^(\d+) samples in range/) || [])[1] || 0);
  log(`run #${stored.id} (${stored.kind}): ${pointsNote}`);
  check(inRange > 100, `stored run #${stored.id} has samples (${pointsNote})`);
  if (stored.kind === 'rotation') {
    check(await op.$$eval('#rotation-metrics tbody tr', (r) => r.length) === 2, 'stored rotation run shows the 1× amplitude per end');
    check(/α/.test(await op.textContent('#run-cur-d')), 'stored rotation run plots the αβ currents');
  }
  await shot(op, '10-run');
  step = 'export CSV';
  const [download] = await Promise.all([op.waitForEvent('download', { timeout: 90000 }), op.click('#btn-export')]);
  const csv = readFileSync(await download.path(), 'utf8');
  check(csv.split('\n').length > 10 && /x_d_m/.test(csv.split('\n')[0]), 'CSV export has a header with x_d_m and rows');
  await op.close();

  // ---------------- viewer ----------------
  step = 'viewer';
  const vw = await newPage(browser, 'viewer');
  await vw.evaluate(() => sessionStorage.clear()).catch(() => {});
  await signIn(vw, server.url, server.tokens.viewer);
  check((await vw.textContent('#session-role')).includes('viewer'), 'role shown as viewer');
  check(await vw.isDisabled('#trip'), 'TRIP disabled for a viewer');
  check((await vw.textContent('#trip-why')).includes('viewer'), 'TRIP shows the reason');
  await vw.waitForSelector('#btn-liftup');
  check(await vw.isDisabled('#btn-liftup') && await vw.isDisabled('#btn-land'), 'lift-up and land disabled');
  await shot(vw, '11-viewer-dashboard');
  for (const [hash, sel] of [['#/step/1', '#btn-store-model'], ['#/step/2', '#btn-design-lqr'], ['#/step/4', '#btn-simulate'], [`#/gainsets/${gainsetId}`, '#btn-activate'],
    ['#/step/6', '#btn-ident-start'], ['#/retune', '#btn-retune']]) {
    step = `viewer ${hash}`;
    await go(vw, hash, sel);
    check(await vw.isDisabled(sel), `${sel} disabled`);
    const why = await vw.$eval(sel, (b) => b.parentElement.querySelector('.why').textContent);
    check(why.includes('viewer'), `${sel} shows the reason (got "${why}")`);
    const inputs = await vw.$$eval('main input:not([type=checkbox]), main textarea', (xs) => xs.filter(x => !x.disabled).length);
    check(inputs === 0, `${hash}: ${inputs} editable inputs for a viewer`);
  }
  await shot(vw, '12-viewer-retune');
  await vw.close();

  step = 'console';
  check(consoleErrors.length === 0, `browser console errors:\n${consoleErrors.join('\n')}`);
  log('PASS');
} catch (e) {
  console.error(`FAIL: ${e.stack || e.message}`);
  for (const p of (browser ? browser.pages() : [])) {
    // The screen as it was when the test failed, and what it said.
    await p.screenshot({ path: join(artifacts, 'failure.png'), fullPage: true, timeout: 20000 }).catch(() => {});
    console.error(`page at failure: ${await p.evaluate(() => `${location.hash}: ${document.querySelector('#problems')?.textContent || ''} | ${document.querySelector('#ident-progress-text')?.textContent || ''}`).catch(() => '?')}`);
  }
  if (consoleErrors.length) console.error(consoleErrors.join('\n'));
  if (server) console.error(`--- server output (tail) ---\n${server.output().slice(-4000)}`);
  process.exitCode = 1;
} finally {
  if (chromium) await chromium.close();
  if (server) {
    const r = await server.stop().catch((e) => { console.error(e.message); process.exitCode = 1; return null; });
    if (r && r.code !== 0 && r.signal === null) { console.error(`bc-server exit code ${r.code} after SIGTERM`); process.exitCode = 1; }
  }
}
