// Rotation tests (paper section 5.2) on the step V page: rotate at 150 or 300 r/min or a custom speed
// (POST /api/rig/rotate; the server records a "rotation" run and judges it), then show the run's 1×
// (synchronous) amplitude per end, the orbit peak and its ISO 14839-2 zone, and the recorded orbit.
import { get, post, qs } from '../api.js';
import { el, opButton, guardInputs, clear, showProblem, fmt } from '../ui.js';
import { session, refreshRig } from '../session.js';
import { orbitPlot } from '../plots.js';
import { orbitRings } from '../live.js';
import { zoneCell } from '../ident_widgets.js';
import { apiRequestExample } from './common.js';

const SPINNABLE = new Set(['levitating', 'rotating']);

/** The metrics of a rotation run (docs/api.md) as a table per end. */
export function rotationMetricsView(m) {
  const ends = ['D', 'ND'];
  const zones = new Map(((m.iso14839_2 && m.iso14839_2.ends) || []).map(e => [e.end, e.zone]));
  const lim = m.iso14839_2 && m.iso14839_2.limits;
  return el('div',
    el('p', `speed ${fmt.g(m.speed_rpm, 4)} r/min (measured ${fmt.g(m.measured_speed_rpm, 5)} r/min) · `,
      el('span#rotation-turns', { dataset: { requested: String(m.revolutions_requested ?? ''), recorded: String(m.revolutions_recorded ?? '') } },
        `${m.revolutions_recorded ?? '—'} of ${m.revolutions_requested ?? '—'} turns recorded`),
      ` (rotor angle advanced ${fmt.g(m.revolutions, 6)} revolutions)`),
    el('table#rotation-metrics', el('thead', el('tr', el('th', 'end'), el('th.num', '1× amplitude (µm)'), el('th.num', 'orbit 0-peak (µm)'), el('th', 'ISO 14839-2 zone'))),
      el('tbody', ends.map(e => el('tr', { dataset: { end: e } }, el('td', e),
        el('td.num', fmt.um((m.sync_amplitude_m || {})[e], 3)), el('td.num', fmt.um((m.orbit_peak_m || {})[e], 3)), el('td', zoneCell(zones.get(e))))))),
    m.iso14839_2 ? el('p.hint', `zone limits (0-peak): ${lim ? `A/B ${fmt.um(lim.ab, 0)} · B/C ${fmt.um(lim.bc, 0)} · C/D ${fmt.um(lim.cd, 0)} µm` : '—'}. Source: ${m.iso14839_2.source || '—'}`) : null);
}

/** Orbits of a stored run per end, from its samples (server-decimated to at most max_points). */
export async function runOrbits(runId, clearance_m, { maxPoints = 4000 } = {}) {
  const ans = await get(`/api/runs/${runId}/samples` + qs({ channels: 'x_d_m,y_d_m,x_nd_m,y_nd_m', max_points: maxPoints }));
  const names = (ans.channels || []).map(c => (typeof c === 'string' ? c : c.name));
  // Raw answers carry values; decimated ones min/max per bucket: the orbit then joins the bucket means.
  const col = (n) => {
    const c = names.indexOf(n);
    if (c < 0) return [];
    if (!ans.decimated) return ans.values[c].map(v => v * 1e6);
    return ans.min[c].map((lo, b) => (lo + ans.max[c][b]) / 2 * 1e6);
  };
  const xs = ['x_d_m', 'y_d_m', 'x_nd_m', 'y_nd_m'].map(col);
  const peak = Math.max(1, ...xs.flat().map(Math.abs));
  const limit = Math.min(clearance_m * 1e6 * 1.15, peak * 1.3);
  const oD = orbitPlot({ title: `D-end orbit (run #${runId})`, limit_um: limit, rings: orbitRings(clearance_m) });
  const oND = orbitPlot({ title: `ND-end orbit (run #${runId})`, limit_um: limit, rings: orbitRings(clearance_m) });
  oD.canvas.id = 'rotation-orbit-d'; oND.canvas.id = 'rotation-orbit-nd';
  oD.draw(xs[0], xs[1]); oND.draw(xs[2], xs[3]);
  return el('div', el('p.hint', `${ans.samples_in_range ?? '—'} samples${ans.decimated ? ' (bucket means of the server\'s min/max decimation)' : ''}`), el('div.orbits', oD.node, oND.node));
}

/** The rotation controls and the latest rotation run's result. */
export function rotationPanel({ clearance }) {
  const state = () => session.rig && session.rig.state;
  const maxRpm = () => (session.rig && Number.isFinite(session.rig.max_speed_rpm) ? session.rig.max_speed_rpm : null);
  const rpm = el('input', { type: 'number', step: 'any', min: '0', id: 'rotate-rpm', value: '150', dataset: { field: 'speed_rpm' } });
  // Whole turns the run records once settled; empty = the server's default (placeholder from the
  // OpenAPI request example). Every rotate button sends it.
  const turns = el('input', { type: 'number', step: '1', min: '1', max: '1000', id: 'rotate-revolutions', placeholder: 'server default', dataset: { field: 'revolutions' } });
  apiRequestExample('/api/rig/rotate').then((ex) => { if (ex && Number.isFinite(ex.revolutions)) turns.placeholder = String(ex.revolutions); }).catch(() => {});
  const result = el('div#rotation-result', el('span.hint', 'loading…'));
  let watching = null, timer = null;
  const needSpin = () => (SPINNABLE.has(state()) ? null : `rig is ${state() || 'unknown'}, rotation needs levitation`);
  async function rotate(speed) {
    // The server records `revolutions` whole turns once the speed has settled (docs/api.md); it
    // refuses more than 120 s of recording at that speed (422 naming revolutions).
    const body = { speed_rpm: speed };
    if (turns.value !== '') body.revolutions = Number(turns.value);
    const r = await post('/api/rig/rotate', body);
    await refreshRig();
    if (r && r.run_id != null) watch(r.run_id);
  }
  const mk = (label, id, speed) => {
    const b = opButton(label, () => rotate(typeof speed === 'function' ? speed() : speed), { extra: needSpin });
    b.querySelector('button').id = id;
    return b;
  };
  const stop = opButton('Stop rotation', async () => { await post('/api/rig/rotate', { speed_rpm: 0 }); await refreshRig(); },
    { extra: () => (state() === 'rotating' ? null : 'not rotating') });
  stop.querySelector('button').id = 'btn-rotate-stop';
  const maxNote = el('span.hint#rotate-max');
  const renderMax = () => {
    const m = maxRpm();
    if (m != null) rpm.max = String(m);
    maxNote.textContent = m != null ? `max ${m} r/min` : 'max 3000 r/min unless configured (docs/api.md; the rig state does not report it, the server checks it)';
  };
  renderMax();
  const offMax = session.onChange(renderMax);
  const row = el('div', el('div.row', mk('150 r/min', 'btn-rotate-150', 150), mk('300 r/min', 'btn-rotate-300', 300)),
    el('div.row', el('label', 'speed ', rpm, ' r/min'), maxNote, mk('Rotate', 'btn-rotate', () => Number(rpm.value)), stop),
    el('div.row', el('label', 'record ', turns, ' turns'), el('span.hint', 'once the speed has settled; 1–1000, at most 120 s of recording at the speed')));
  guardInputs(row, [rpm, turns]);

  async function show(run) {
    const head = el('p', el('a', { href: `#/runs/${run.id}` }, `rotation run #${run.id}`), ` · ${run.status}${run.status_detail ? ' · ' + run.status_detail : ''}`);
    if (run.status === 'running') {
      const n = (run.config && run.config.revolutions) || 'the requested';
      clear(result, head, el('span.hint', `recording: waiting for the speed to settle (within 3 % for 1 s), then ${n} turns…`));
      return;
    }
    const m = run.metrics || {};
    clear(result, head, Object.keys(m).length ? rotationMetricsView(m) : el('span.hint', 'no metrics stored'), el('span.hint', 'loading the orbit…'));
    try { result.lastChild.replaceWith(await runOrbits(run.id, clearance.value)); } catch (e) { showProblem(e); }
  }
  function watch(id) {
    watching = id;
    clearTimeout(timer);
    const tick = async () => {
      try {
        const run = await get(`/api/runs/${id}`);
        if (watching !== id) return;
        await show(run);
        if (run.status === 'running') timer = setTimeout(tick, 1000);
      } catch (e) { showProblem(e); }
    };
    tick();
  }
  get('/api/runs' + qs({ kind: 'rotation', page_size: 1 })).then((r) => {
    const last = (r.runs || [])[0];
    if (last) watch(last.id); else clear(result, el('span.hint', 'no rotation run stored yet'));
  }).catch(showProblem);
  return { node: el('div', row, el('h3', 'Latest rotation run'), result), destroy() { offMax(); clearTimeout(timer); watching = null; } };
}
