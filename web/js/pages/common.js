// Pieces several pages share: rig controls, the rig/loop-health card, the event log, gain-set picker.
import { get, post, qs, request } from '../api.js';
import { el, opButton, showProblem, fmt } from '../ui.js';
import { session, refreshRig } from '../session.js';
import { stream } from '../stream.js';
import { backupClearance } from '../live.js';

export const FALLBACK_CLEARANCE = { value: 0.3e-3, key: 'model gives no clearance; 0.3 mm from the paper (C_min)' };

export async function clearanceFromModel() {
  try { return backupClearance(await get('/api/model')) || FALLBACK_CLEARANCE; }
  catch (e) { showProblem(e); return FALLBACK_CLEARANCE; }
}

const LIFTABLE = new Set(['landed']);
const LANDABLE = new Set(['lifting', 'levitating', 'identifying', 'rotating']);

// The API's own description decides which rig commands exist (a reset from `tripped` appears only
// when the server offers POST /api/rig/reset).
let openapi = null;
async function openapiDoc() {
  if (!openapi) { try { openapi = await get('/api/openapi.json'); } catch { openapi = { paths: {} }; } }
  return openapi;
}
export async function apiHasPath(path) {
  return Object.keys((await openapiDoc()).paths || {}).includes(path);
}

/** Rig states in which the server does not switch gain sets (RigService::activate_gain_set: 409). */
const NO_GAIN_SWITCH = new Set(['lifting', 'landing', 'identifying']);

/** Why gain set `id` cannot be activated now, or null: none chosen, already active, or a rig state
 *  in which the server refuses the switch (so the button waits instead of drawing a 409). */
export function activationBlocked(id) {
  if (id == null || Number.isNaN(id)) return 'no gain set';
  const rig = session.rig;
  if (rig && rig.active_gainset_id === id) return 'already active';
  if (rig && NO_GAIN_SWITCH.has(rig.state)) return `rig is ${rig.state}: gain sets are not switched while lifting, landing or identifying`;
  return null;
}

/** The request example the API publishes for a route (OpenAPI requestBody example), or null. */
export async function apiRequestExample(path, method = 'post') {
  const op = ((await openapiDoc()).paths || {})[path];
  const ex = op && op[method] && op[method].requestBody && op[method].requestBody.content && op[method].requestBody.content['application/json'];
  return ex && ex.example && typeof ex.example === 'object' ? ex.example : null;
}

/** Lift-up / land buttons (and reset, if the API has it), enabled by role, control and rig state. */
export function rigControls({ gainsetId } = {}) {
  const state = () => session.rig && session.rig.state;
  // Reference profile from the backup bearings: a step (as in the paper) or a ramp over ramp_s.
  const profile = el('select#liftup-profile', el('option', { value: 'step' }, 'step'), el('option', { value: 'ramp' }, 'ramp'));
  const rampS = el('input#liftup-ramp-s', { type: 'number', step: '0.05', min: '0.001', max: '10', value: '0.2', title: 'ramp duration, s' });
  const lift = opButton('Lift up', async () => {
    const body = { profile: profile.value };
    if (profile.value === 'ramp') body.ramp_s = Number(rampS.value);
    const g = gainsetId ? gainsetId() : null;
    if (g) body.gainset_id = g;
    await post('/api/rig/liftup', body);
    await refreshRig();
  }, { cls: 'primary', extra: () => LIFTABLE.has(state()) ? null : `rig is ${state() || 'unknown'}, lift-up needs landed` });
  lift.querySelector('button').id = 'btn-liftup';
  const land = opButton('Land', async () => { await post('/api/rig/land', {}); await refreshRig(); },
    { extra: () => LANDABLE.has(state()) ? null : `rig is ${state() || 'unknown'}, nothing to land` });
  land.querySelector('button').id = 'btn-land';
  const row = el('div.row', el('label', 'profile ', profile), el('label', 'ramp ', rampS, ' s'), lift, land);
  apiHasPath('/api/rig/reset').then((has) => {
    if (!has) {
      row.append(el('span.hint#no-reset', { title: 'the loop supports tripped → landed, the REST API does not expose it yet' }, 'no reset in this API: a tripped rig stays tripped until the server restarts'));
      return;
    }
    const reset = opButton('Reset trip', async () => { await post('/api/rig/reset', {}); await refreshRig(); },
      { extra: () => state() === 'tripped' ? null : 'only a tripped rig is reset' });
    reset.querySelector('button').id = 'btn-reset';
    row.append(reset);
  });
  return row;
}

/** Rig state, counters (loop health) and stream health; re-rendered on every session change. */
export function rigCard() {
  const body = el('div');
  const render = () => {
    const r = session.rig || {};
    const c = r.counters || {};
    body.replaceChildren(el('dl.meta',
      el('dt', 'state'), el('dd', { id: 'dash-state' }, r.state || '—'),
      el('dt', 'rig'), el('dd', r.rig || '—'),
      el('dt', 'active gain set'), el('dd', r.active_gainset_id != null ? el('a', { href: `#/gainsets/${r.active_gainset_id}` }, `#${r.active_gainset_id}`) : 'none'),
      el('dt', 'speed'), el('dd', `${Number.isFinite(r.speed_rpm) ? r.speed_rpm.toFixed(0) : '—'} r/min`),
      el('dt', 'recording'), el('dd', r.recording_run_id != null ? el('a', { href: `#/runs/${r.recording_run_id}` }, `run #${r.recording_run_id}`) : '—'),
      el('dt', 'last trip'), el('dd', r.last_trip ? `${r.last_trip.cause} (cycle ${r.last_trip.cycle})` : '—')),
    el('h3', 'Loop health'),
    el('table', el('tbody',
      [['cycles', c.cycles], ['overruns', c.overruns], ['late wake-ups', c.late_wakeups], ['dropped telemetry', c.dropped_telemetry],
        ['trips', c.trips], ['touchdowns', c.touchdowns], ['stream frame gaps (this tab)', stream.gaps]]
        .map(([k, v]) => el('tr', el('td', k), el('td.num', v ?? '—'))))));
  };
  render();
  const off = session.onChange(render);
  return { node: body, destroy: off };
}

/**
 * Event log: the stored events (GET /api/events) plus live ones from the stream, newest first. The
 * two overlap (an event pushed while the page of stored ones was being read is in both) and can arrive
 * in either order: each event is shown once, at its place by event time.
 */
export function eventLog() {
  const list = el('div.events', { id: 'event-log' });
  const shown = new Set();
  const line = (e) => el('div.ev' + (e.kind === 'trip' ? '.trip' : ''), { dataset: { time: e.time || '' } },
    el('span.t', e.time ? fmt.time(e.time) : ''), el('b', e.kind || 'event'), ' ', e.actor ? `by ${e.actor} ` : '',
    e.details && (typeof e.details === 'string' || Object.keys(e.details).length)
      ? el('span.hint', typeof e.details === 'string' ? e.details : JSON.stringify(e.details)) : '');
  const add = (e) => {
    const key = `${e.time}|${e.kind}|${e.actor}|${JSON.stringify(e.details ?? null)}`;
    if (shown.has(key)) return;
    shown.add(key);
    // ISO 8601 UTC times of one format sort as strings.
    const later = [...list.children].find(n => (n.dataset.time || '') < (e.time || ''));
    list.insertBefore(line(e), later || null);
    while (list.children.length > 200) list.lastChild.remove();
  };
  get('/api/events' + qs({ page_size: 50 })).then((r) => {
    for (const e of (Array.isArray(r) ? r : (r.events || []))) add(e);
  }).catch(showProblem);
  const off = stream.on('event', add);
  return { node: list, destroy: off };
}

/** A <select> of gain sets (newest first); value = id. */
export async function gainsetPicker({ id, preferActive = true } = {}) {
  const sel = el('select', { id });
  const r = await get('/api/gainsets' + qs({ page_size: 100 }));
  const list = Array.isArray(r) ? r : (r.gainsets || r.items || []);
  // Ask the rig rather than the last polled state: a gain set activated a moment ago must be the
  // one preselected, never the newest design by accident.
  let active = session.rig && session.rig.active_gainset_id;
  try { active = (await get('/api/rig/state')).active_gainset_id; } catch { /* keep the polled value */ }
  for (const g of list) {
    sel.append(el('option', { value: String(g.id) }, `#${g.id} ${g.method || ''} ${g.stable === false ? '(unstable)' : ''}${g.id === active ? ' · active' : ''}`));
  }
  if (preferActive && active != null && list.some(g => g.id === active)) sel.value = String(active);
  return { sel, list };
}

/**
 * A button that downloads an authenticated GET (the Bearer header cannot ride on a plain link): the
 * answer becomes a blob URL clicked as a download named `filename`.
 */
export function downloadButton(label, path, filename, { id } = {}) {
  return el('button', { type: 'button', id, onclick: async () => {
    try {
      const res = await request('GET', typeof path === 'function' ? path() : path, undefined, { raw: true });
      const blob = await res.blob();
      const a = el('a', { href: URL.createObjectURL(blob), download: typeof filename === 'function' ? filename() : filename });
      document.body.append(a); a.click(); a.remove();
      setTimeout(() => URL.revokeObjectURL(a.href), 10000);
    } catch (e) { showProblem(e); }
  } }, label);
}
