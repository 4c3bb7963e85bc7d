// Shell: sign-in, top bar (rig state, counters, control lease, TRIP on every page), hash router.
import { get, post, setToken, token, ApiError } from './api.js';
import { el, clear, showProblem, clearProblems, refreshGuards } from './ui.js';
import { session, disabledReason, refreshWho, refreshControl, refreshRig, takeControl, releaseControl, setRig, rigClockMayRestart, signOut } from './session.js';
import { stream } from './stream.js';
import { storage, refreshStorage, forgetStorage, useText, bytesText } from './storage.js';
import * as dashboard from './pages/dashboard.js';
import * as model from './pages/model.js';
import * as design from './pages/design.js';
import * as simulate from './pages/simulate.js';
import * as liftup from './pages/liftup.js';
import * as ident from './pages/ident.js';
import * as retune from './pages/retune.js';
import * as gainsets from './pages/gainsets.js';
import * as runs from './pages/runs.js';
import * as run from './pages/run.js';
import * as report from './pages/report.js';

const routes = [
  [/^#\/dashboard$/, dashboard, 'dashboard'],
  [/^#\/step\/1$/, model, 'step1'],
  [/^#\/step\/2$/, design, 'step2'],
  [/^#\/step\/3$/, design, 'step2'],
  [/^#\/step\/4$/, simulate, 'step4'],
  [/^#\/step\/5$/, liftup, 'step5'],
  [/^#\/step\/6$/, ident, 'step6'],
  [/^#\/retune$/, retune, 'retune'],
  [/^#\/gainsets(?:\/(\d+))?$/, gainsets, 'gainsets'],
  [/^#\/runs$/, runs, 'runs'],
  [/^#\/runs\/(\d+)$/, run, 'runs'],
  [/^#\/report$/, report, 'report'],
];

const $ = (id) => document.getElementById(id);
let cleanup = null;
let pollTimer = null;

async function route() {
  if (!session.who) return;
  const [hash, query] = (location.hash || '#/dashboard').split('?');
  const hit = routes.find(([re]) => re.test(hash));
  if (!hit) { location.hash = '#/dashboard'; return; }
  const [re, page, navKey] = hit;
  const params = hash.match(re).slice(1);
  for (const a of document.querySelectorAll('#nav a')) a.classList.toggle('active', a.dataset.page === navKey);
  if (cleanup) { try { cleanup(); } catch (e) { console.warn(e); } cleanup = null; }
  clearProblems();
  const main = clear($('main'));
  try { cleanup = (await page.mount(main, params, new URLSearchParams(query || ''))) || null; }
  catch (e) { showProblem(e); }
  refreshGuards();
}

// ---- top bar -----------------------------------------------------------------------------------------
let rigError = null;   // the last GET /api/rig/state failure (e.g. 503: no rig running), shown on the badge
function renderTop() {
  const r = session.rig;
  const st = $('rig-state');
  st.textContent = r ? r.state : rigError ? `no rig (${rigError.status || 'error'})` : '—';
  st.dataset.state = r ? r.state : rigError ? 'fault' : 'unknown';
  st.title = rigError && !r ? (rigError.problem && rigError.problem.detail) || rigError.message : '';
  $('rig-gainset').textContent = r && r.active_gainset_id != null ? `#${r.active_gainset_id}` : 'none';
  const c = (r && r.counters) || {};
  $('rig-overruns').textContent = c.overruns ?? '—';
  $('rig-dropped').textContent = c.dropped_telemetry ?? '—';
  $('rig-trips').textContent = c.trips ?? '—';
  // Recorded samples are stored in the background: a failed write (disk full) must not go unseen.
  const rec = (r && r.recorder) || {};
  // So must a recording that stopped because its samples did not fit the budget even after eviction.
  const fail = $('rig-storage');
  const stopped = rec.recording_stopped || null;
  fail.hidden = !(rec.storage_write_failures > 0) && !stopped;
  fail.textContent = fail.hidden ? '' : rec.storage_write_failures > 0
    ? `storage ✖ ${rec.storage_write_failures} failed writes` : 'storage ✖ recording stopped: no room';
  fail.title = rec.storage_last_error || stopped || '';
  const w = session.who;
  $('session-role').textContent = w ? `${w.name} · ${w.role}` : 'not signed in';
  const trip = $('trip');
  const why = disabledReason('trip');
  trip.disabled = !!why;
  $('trip-why').textContent = why || '';
  renderControl();
}
function renderControl() {
  const box = $('control-box');
  const w = session.who, c = session.control;
  if (!w || w.role !== 'operator') { box.replaceChildren(); box.dataset.key = ''; return; }
  const holder = c && c.holder;
  const text = w.holds_control ? `control: you (lease ${Math.round(c?.lease_expires_in_s ?? 0)} s)` : holder ? `control: ${holder}` : 'control: free';
  const label = w.holds_control ? 'Renew' : 'Take control';
  const key = `${text}|${label}`;
  if (box.dataset.key === key) return;   // unchanged: keep the buttons (no flicker, clicks land)
  box.dataset.key = key;
  const take = el('button', { type: 'button', id: 'take-control', onclick: () => takeControl().catch(showProblem) }, label);
  const rel = w.holds_control ? el('button.quiet', { type: 'button', id: 'release-control', onclick: () => releaseControl().catch(showProblem) }, 'Release') : null;
  box.replaceChildren(el('span.hint', text), ' ', take, ' ', rel || '');
}
session.onChange(renderTop);

// Storage used / budget (GET /api/storage), refreshed by the poll and by every `storage` event.
function renderStorage() {
  const f = storage.figures;
  const node = $('storage-use');
  const { text, full } = useText(f);
  node.textContent = text;
  node.dataset.full = String(full);
  node.title = f ? [`budget ${f.budget_bytes == null ? 'unlimited' : bytesText(f.budget_bytes)} (${f.budget_source})`,
    `pinned ${bytesText(f.pinned_bytes)} in ${f.pinned_runs} run(s)`, `summaries ${bytesText(f.summary_bytes)}`,
    `evicted ${f.evicted_runs} run(s), ${bytesText(f.evicted_bytes)} freed`, `disk free ${bytesText(f.disk_free_bytes)}`,
    f.last_recording_stopped ? `last recording stopped: ${f.last_recording_stopped.reason || ''}` : ''].filter(Boolean).join('\n') : '';
}
storage.onChange(renderStorage);

$('trip').addEventListener('click', async () => {
  try { await post('/api/rig/trip', { reason: 'operator pressed TRIP in the UI' }); await refreshRig(); }
  catch (e) { showProblem(e); }
});
$('logout').addEventListener('click', () => logout());

// ---- sign-in -----------------------------------------------------------------------------------------
function showLogin(message) {
  $('login').hidden = false;
  $('login-error').hidden = !message;
  $('login-error').textContent = message || '';
  $('login-token').focus();
}
function logout(message) {
  setToken(null);
  stream.close();
  clearInterval(pollTimer);
  signOut();
  forgetStorage();
  clear($('main'));
  if (cleanup) { try { cleanup(); } catch { /* page already gone */ } cleanup = null; }
  showLogin(message);
}
async function start() {
  try { await refreshWho(); }
  catch (e) {
    if (e instanceof ApiError && e.status === 401) { logout('Token not accepted (401). Check it and try again.'); return false; }
    throw e;
  }
  $('login').hidden = true;
  stream.connect();
  const [, rig] = await Promise.allSettled([refreshControl(), refreshRig()]);
  if (rig.status === 'rejected') { rigError = rig.reason; showProblem(rig.reason); }
  refreshStorage().catch(() => {});
  clearInterval(pollTimer);
  let tick = 0;
  pollTimer = setInterval(() => {
    if (++tick % 5 === 0) refreshStorage().catch(() => {});   // the use grows while a run records
    refreshRig().then(() => { rigError = null; }).catch((e) => { rigError = e; renderTop(); });
    if (session.who && session.who.role === 'operator') refreshControl().catch(() => {});
  }, 1000);
  await route();
  return true;
}
$('login-form').addEventListener('submit', async (ev) => {
  ev.preventDefault();
  setToken($('login-token').value.trim());
  $('login-token').value = '';
  try { await start(); } catch (e) { logout(e.message); }
});
window.addEventListener('bc:unauthorized', () => { if (session.who) logout('Session no longer valid (401).'); });
window.addEventListener('hashchange', route);

stream.on('state', (msg) => { const { op, ...s } = msg; setRig(s); });
stream.on('event', (e) => { if (e && e.kind === 'storage') refreshStorage().catch(() => {}); });
stream.on('status', (s) => {
  if (!s.connected) rigClockMayRestart();
  const node = $('stream-status');
  node.dataset.ok = String(!!s.connected);
  node.textContent = s.connected ? 'stream ●' : `stream ○ ${s.detail || ''}`;
});
stream.on('dropped', (d) => {
  const node = $('stream-status');
  node.textContent = `stream ● dropped ${d.frames} frames (${d.reason || 'slow client'})`;
});

// Health first (no token needed) so a dead server is reported, then the stored token if any.
(async () => {
  try { const h = await get('/api/health'); document.title = `BC commissioning · ${h.rig || ''} · ${h.version || ''}`; }
  catch (e) { showProblem(e); }
  if (token()) { try { await start(); } catch (e) { showProblem(e); } }
  else showLogin();
})();
