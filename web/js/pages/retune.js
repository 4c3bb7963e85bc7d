// Retune (after step VI): pick a stored identification run, POST /api/retune (a server job: fit the
// flexible model to the measured FRF, redesign LQR with the bending mode), then show the fitted
// parameters against the model they started from with the fit residual, the predicted closed loop
// (z-plane map of the existing pole map), sensitivity peak per axis with its ISO 14839-3 zone, and
// stability; Activate goes through POST /api/gainsets/{id}/activate (refusals shown as the server's
// problem detail). A stored retune run (kind "retune", the same JSON as its metrics) opens the same view.
import { get, post, qs } from '../api.js';
import { el, opButton, guardInputs, progressBar, clear, showProblem, problemView, fmt, cplx } from '../ui.js';
import { refreshRig } from '../session.js';
import { zPlane } from '../plots.js';
import { runJob } from './design.js';
import { identificationRuns, zoneCell } from '../ident_widgets.js';
import { activationBlocked } from './common.js';

const PARAM_LABELS = {
  position_stiffness_n_per_m: ['K_x (position stiffness)', 'N/m'],
  current_stiffness_n_per_a: ['K_i (current stiffness)', 'N/A'],
  bending_frequency_hz: ['first bending mode f', 'Hz'],
  bending_damping_ratio: ['bending mode ζ', ''],
  shape_bearing: ['mode shape at bearings φ_a', ''],
  shape_sensor: ['mode shape at sensors φ_c', ''],
  actuator_bandwidth_rad_s: ['actuator bandwidth', 'rad/s'],
  actuator_delay_s: ['drive dead time', 's'],
  latency_cycles: ['loop latency', 'cycles'],
};

/** Rows (parameter, end, start value, fitted, change %) of fit.parameters vs fit.initial_parameters. */
function fitRows(fit) {
  const p = fit.parameters || {}, p0 = fit.initial_parameters || {};
  const rows = [];
  for (const [k, v] of Object.entries(p)) {
    const [label, unit] = PARAM_LABELS[k] || [k, ''];
    const vs = Array.isArray(v) ? v : [v];
    const v0s = Array.isArray(p0[k]) ? p0[k] : [p0[k]];
    vs.forEach((x, i) => {
      const x0 = v0s[i];
      const change = Number.isFinite(x) && Number.isFinite(x0) && x0 !== 0 ? (x - x0) / Math.abs(x0) * 100 : NaN;
      rows.push(el('tr', { dataset: { param: k + (vs.length > 1 ? `.${i}` : '') } },
        el('td', label), el('td', vs.length === 2 ? ['D', 'ND'][i] : vs.length > 1 ? String(i) : ''),
        el('td.num', fmt.g(x0, 6)), el('td.num', fmt.g(x, 6)), el('td', unit),
        el('td.num', Number.isFinite(change) ? `${change >= 0 ? '+' : ''}${change.toFixed(2)} %` : '—')));
    });
  }
  return rows;
}

/** The retune answer (POST /api/retune, or a retune run's metrics) as cards. */
function retuneView(r, { onActivated } = {}) {
  const fit = r.fit || {}, d = r.design || {};
  const zp = zPlane({ title: 'predicted closed loop (z-plane): controller ×, observer ○' });
  queueMicrotask(() => zp.draw([
    { label: 'closed loop', poles: (d.closed_loop_poles || []).map(cplx), marker: 'x', color: '#4fb3ff' },
    { label: 'observer', poles: (d.observer_poles || []).map(cplx), marker: 'o', color: '#ffb14f' },
  ]));
  const peaks = d.sensitivity_peak || [];
  const meas = d.predicted_on_measured || null;
  const lim = d.limits;
  const gid = r.gainset_id;
  // What the activation did, next to the button: the rig's answer, or the server's problem detail
  // when it refused (the banner shows it too, with the field outlined).
  const activateStatus = el('div#retune-activate-status', { dataset: { status: '' } });
  const activate = opButton(`Activate gain set #${gid}`, async () => {
    activateStatus.dataset.status = 'sending';
    clear(activateStatus, el('span.hint', `activating gain set #${gid}…`));
    try {
      await post(`/api/gainsets/${gid}/activate`, {});
    } catch (e) {
      activateStatus.dataset.status = 'refused';
      clear(activateStatus, el('span.fail', `activation of gain set #${gid} refused:`), problemView(e));
      throw e;
    }
    const rig = await refreshRig();
    const active = rig && rig.active_gainset_id === gid;
    activateStatus.dataset.status = active ? 'active' : 'unconfirmed';
    clear(activateStatus, active ? el('span.pass', `gain set #${gid} is active on the rig (${rig.state})`)
      : el('span.fail', `accepted, but the rig reports gain set #${rig && rig.active_gainset_id} active`));
    if (onActivated) onActivated();
  }, { cls: 'primary', extra: () => activationBlocked(gid) });
  activate.querySelector('button').id = 'btn-retune-activate';
  return el('div.grid2',
    el('div.card', el('h2', 'Fitted model', el('span.hint', `model #${r.model_id ?? '—'} from identification run #${r.identification_run_id ?? '—'}`)),
      el('dl.meta#retune-fit',
        el('dt', 'converged'), el('dd', fit.converged ? el('span.pass', 'yes') : el('span.fail', 'no')),
        el('dt', 'iterations'), el('dd', String(fit.iterations ?? '—')),
        el('dt', 'residual RMS (start → fit)'), el('dd#retune-residual', `${fmt.g(fit.initial_rms, 4)} → ${fmt.g(fit.final_rms, 4)}`),
        el('dt', 'RMS log error'), el('dd', fmt.g(fit.rms_log_error, 4)),
        el('dt', 'max error'), el('dd', `${fmt.g(fit.max_magnitude_error_db, 3)} dB, ${fmt.g(fit.max_phase_error_deg, 3)}°`),
        el('dt', 'frequencies fitted'), el('dd', String(fit.points ?? '—'))),
      el('div.scroll', el('table#retune-params', el('thead', el('tr', el('th', 'parameter'), el('th', 'end'), el('th.num', 'model (start)'), el('th.num', 'fitted'), el('th', 'unit'), el('th.num', 'change'))),
        el('tbody', fitRows(fit))))),
    el('div.card', el('h2', 'Predicted closed loop', el('span.hint', `gain set #${gid ?? '—'}`)),
      el('dl.meta',
        el('dt', 'stable'), el('dd#retune-stable', d.stable ? el('span.pass', 'yes') : el('span.fail', 'NO')),
        el('dt', 'spectral radius'), el('dd', `controller ${fmt.g(d.controller_spectral_radius, 6)} · observer ${fmt.g(d.observer_spectral_radius, 6)}`),
        el('dt', 'worst sensitivity peak'), el('dd', `${fmt.g(d.worst_peak, 4)} (${Number.isFinite(d.worst_peak) ? (20 * Math.log10(d.worst_peak)).toFixed(1) : '—'} dB)`),
        el('dt', 'ISO 14839-3 zone'), el('dd#retune-zone', zoneCell(d.zone)),
        meas ? el('dt', 'on the measured plant') : null,
        meas ? el('dd#retune-zone-measured', `peak ${fmt.g(meas.worst_peak, 4)}, zone `, zoneCell(meas.zone)) : null),
      el('table#retune-peaks', el('thead', el('tr', el('th', 'axis'), el('th.num', 'peak |S| (model)'), el('th.num', 'at (Hz)'), el('th.num', 'peak |S| (measured G)'))),
        el('tbody', peaks.map((p, i) => el('tr', el('td', ['x_D', 'y_D', 'x_ND', 'y_ND'][i] || String(i)), el('td.num', fmt.g(p, 4)),
          el('td.num', fmt.g((d.sensitivity_peak_hz || [])[i], 4)), el('td.num', meas && meas.sensitivity_peak ? fmt.g(meas.sensitivity_peak[i], 4) : '—'))))),
      el('p.hint', `zone limits (peak |S|): ${lim ? `A/B ${lim.ab} · B/C ${lim.bc} · C/D ${lim.cd}` : '—'}. Source: ${d.source || '—'}`),
      el('div.row', activate, gid != null ? el('a', { href: `#/gainsets/${gid}` }, 'inspect the gain set') : null),
      activateStatus,
      zp.node));
}

export async function mount(main, _params, query) {
  const runSel = el('select#retune-run', { dataset: { field: 'identification_run_id' } });
  const list = (await identificationRuns()).filter(r => r.status === 'completed' || r.status === 'aborted');
  runSel.append(...list.map(r => el('option', { value: String(r.id) }, `#${r.id} · ${r.status} · ${fmt.time(r.started)}`)));
  if (query.get('run')) runSel.value = query.get('run');
  const mOut = el('input', { type: 'number', step: 'any', id: 'retune-mout', placeholder: 'server default', dataset: { field: 'max_output_deviation_m' } });
  const uMax = el('input', { type: 'number', step: 'any', id: 'retune-umax', placeholder: 'server default', dataset: { field: 'max_input_a' } });
  const wI = el('input', { type: 'number', step: 'any', id: 'retune-wi', placeholder: 'server default', dataset: { field: 'integral_weight' } });
  const fields = el('div', el('div.row', el('label', 'identification run ', runSel)),
    el('div.row', el('label', 'max output deviation ', mOut, ' µm'), el('label', 'max input ', uMax, ' A'), el('label', 'integral weight ', wI)));
  guardInputs(fields, [runSel, mOut, uMax, wI]);
  const bar = progressBar();
  const result = el('div#retune-result');
  const show = (r) => clear(result, retuneView(r));
  const go = opButton('Run retune', async () => {
    const body = { identification_run_id: Number(runSel.value) };
    if (mOut.value !== '') body.max_output_deviation_m = Number(mOut.value) / 1e6;
    if (uMax.value !== '') body.max_input_a = Number(uMax.value);
    if (wI.value !== '') body.integral_weight = Number(wI.value);
    const r = await runJob(bar, 'retune', () => post('/api/retune', body), '/api/retune');
    show(r);
    fillStored().catch(showProblem);
  }, { cls: 'primary', extra: () => (runSel.value ? null : 'no finished identification run: run step VI first') });
  go.querySelector('button').id = 'btn-retune';

  // Stored retune runs: their metrics hold the same answer.
  const storedSel = el('select#retune-stored');
  async function fillStored() {
    const r = await get('/api/runs' + qs({ kind: 'retune', page_size: 100 }));
    storedSel.replaceChildren(el('option', { value: '' }, '—'), ...(r.runs || []).map(x => el('option', { value: String(x.id) }, `#${x.id} · ${x.status} · ${fmt.time(x.started)}`)));
  }
  storedSel.addEventListener('change', async () => {
    if (!storedSel.value) return;
    try { const run = await get(`/api/runs/${Number(storedSel.value)}`); show(run.metrics || {}); } catch (e) { showProblem(e); }
  });
  await fillStored().catch(showProblem);
  main.append(
    el('div.grid2',
      el('div.card', el('h2', 'Retune from an identification'),
        el('p.hint', 'Fits K_x and K_i per bearing and the first bending mode (frequency, damping, shape at bearings and sensors) to the measured FRF, stores the result as a new model version, and redesigns LQR on it with the bending mode included. Nothing changes on the rig until you activate the new gain set.'),
        fields, go, bar.node),
      el('div.card', el('h2', 'Stored retunes'), el('div.row', el('label', 'retune run ', storedSel)),
        el('p.hint', 'Opens a stored retune result (the run keeps the same JSON as its metrics).'))),
    result);
}
