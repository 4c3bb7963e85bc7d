// Step VI: identification in full levitation (docs/api.md "Identification, retune, rotation").
// Plan form → POST /api/identifications; progress (bar, time left) from ident_progress messages (and
// GET /api/identifications/{id} when the stream is quiet); a Bode plot of the selected element that
// builds up live from ident_point messages and, once the run has ended, shows the stored indirect
// estimate G with the design model overlaid; the first bending mode and the ISO 14839-3 / 14839-2
// zones as the server evaluated them; a second stored run can be overlaid; FRF export as CSV and .mat.
import { get, post, qs } from '../api.js';
import { el, opButton, guardInputs, progressBar, clear, showProblem, fmt } from '../ui.js';
import { session } from '../session.js';
import { stream } from '../stream.js';
import { bodePlot } from '../bode.js';
import { RADIAL, INPUTS, FINISHED, liveCurve, frfCurves, progressText, olderProgress } from '../ident_data.js';
import { downloadButton, apiRequestExample } from './common.js';

/** Stored identification runs, newest first. */
export async function identificationRuns() {
  const r = await get('/api/runs' + qs({ kind: 'identification', page_size: 100 }));
  return r.runs || [];
}

/** Zone cell coloured by zone letter. */
export function zoneCell(z) { return el('span.zone', { dataset: { zone: z || '' } }, z || '—'); }

/** ISO 14839-3 (sensitivity peaks per axis) and 14839-2 (orbit) tables, with limits and source. */
export function isoViews(iso3, iso2) {
  const lim = (l, f) => (l ? `A/B ${f(l.ab)} · B/C ${f(l.bc)} · C/D ${f(l.cd)}` : '—');
  const s3 = iso3 ? el('div#iso3',
    el('h3', 'ISO 14839-3: sensitivity peak per axis'),
    el('p.hint', iso3.quantity || ''),
    el('table#iso3-table', el('thead', el('tr', el('th', 'axis'), el('th.num', 'peak'), el('th.num', 'peak (dB)'), el('th.num', 'at (Hz)'), el('th', 'zone'))),
      el('tbody', (iso3.axes || []).map(a => el('tr', { dataset: { axis: a.axis } }, el('td', a.axis), el('td.num', fmt.g(a.peak, 4)),
        el('td.num', Number.isFinite(a.peak) ? (20 * Math.log10(a.peak)).toFixed(1) : '—'), el('td.num', fmt.g(a.peak_hz, 4)), el('td', zoneCell(a.zone)))),
      el('tr', el('th', 'worst'), el('td.num', fmt.g(iso3.worst_peak, 4)), el('td'), el('td'), el('td#iso3-zone', zoneCell(iso3.zone))))),
    el('p.hint', `zone limits (peak |S|): ${lim(iso3.limits, v => fmt.g(v, 3))}. Source: ${iso3.source || '—'}`))
    : el('p.hint', 'ISO 14839-3: not evaluated (needs the finished estimate).');
  const s2 = iso2 ? el('div#iso2',
    el('h3', 'ISO 14839-2: orbit during the run'),
    el('p.hint', iso2.quantity || ''),
    el('table#iso2-table', el('thead', el('tr', el('th', 'end'), el('th.num', 'peak (µm)'), el('th', 'zone'))),
      el('tbody', (iso2.ends || []).map(e => el('tr', el('td', e.end), el('td.num', fmt.um(e.peak_m, 2)), el('td', zoneCell(e.zone)))),
        el('tr', el('th', 'overall'), el('td'), el('td#iso2-zone', zoneCell(iso2.zone))))),
    el('p.hint', `zone limits (0-peak): ${lim(iso2.limits, v => `${fmt.um(v, 0)} µm`)}. Source: ${iso2.source || '—'}`))
    : el('p.hint', 'ISO 14839-2: not evaluated yet.');
  return el('div', s3, s2);
}

function numberInput(id, field, { step = 'any', min, max, placeholder = 'server default' } = {}) {
  return el('input', { type: 'number', step, min, max, id, placeholder, dataset: { field } });
}

export async function mount(main, _params, query) {
  // ---- plan form ------------------------------------------------------------------------------------
  const inputBoxes = INPUTS.map(name => el('input', { type: 'checkbox', value: name, checked: name !== 'z', id: `ident-in-${name}` }));
  const fMin = numberInput('ident-fmin', 'f_min_hz');
  const fMax = numberInput('ident-fmax', 'f_max_hz');
  const points = numberInput('ident-points', 'points', { step: '1', min: '1', max: '160' });
  const target = numberInput('ident-target', 'target_displacement_m');
  const curCap = numberInput('ident-current-cap', 'current_amplitude_limit_a');
  // Abort envelope: any cycle with a current demand above current_limit_a or a sensor above
  // displacement_limit_m stops the excitation (the rotor stays up). The server caps them at the
  // drive current limit and the backup clearance of the machine model (422 naming the field).
  const curLimit = numberInput('ident-current-limit', 'current_limit_a', { min: '0.1' });
  const dispLimit = numberInput('ident-displacement-limit', 'displacement_limit_m', { min: '1' });
  const envelopeNote = el('span.hint#ident-envelope-max', '');
  const extra = el('input', { type: 'text', id: 'ident-extra', placeholder: 'e.g. 560, 600, 640', dataset: { field: 'extra_frequencies_hz' }, size: 18 });
  const refine = el('input', { type: 'checkbox', id: 'ident-refine', dataset: { field: 'refine_mode' } });
  const form = el('div',
    el('div.row', el('span', 'inputs'), INPUTS.map((n, k) => el('label', inputBoxes[k], ` ${n}`))),
    el('div.row', el('label', 'band ', fMin, ' – ', fMax, ' Hz'), el('label', 'points per input ', points)),
    el('div.row', el('label', 'target |y| ', target, ' µm'), el('label', 'current amplitude cap ', curCap, ' A')),
    el('div.row', el('span', 'abort envelope'), el('label', 'current demand ', curLimit, ' A'),
      el('label', 'displacement ', dispLimit, ' µm'), envelopeNote),
    el('div.row', el('label', 'extra frequencies ', extra, ' Hz'), el('label', refine, ' refine around the mode (second pass)')));
  guardInputs(form, [...inputBoxes, fMin, fMax, points, target, curCap, curLimit, dispLimit, extra, refine]);
  // Defaults shown as placeholders come from the request example the API publishes (OpenAPI).
  apiRequestExample('/api/identifications').then((ex) => {
    if (!ex) return;
    const ph = (input, v, scale = 1) => { if (Number.isFinite(v)) input.placeholder = String(+(v * scale).toPrecision(6)); };
    ph(fMin, ex.f_min_hz); ph(fMax, ex.f_max_hz); ph(points, ex.points); ph(target, ex.target_displacement_m, 1e6); ph(curCap, ex.current_amplitude_limit_a);
    ph(curLimit, ex.current_limit_a); ph(dispLimit, ex.displacement_limit_m, 1e6);
    if (Array.isArray(ex.inputs)) for (const b of inputBoxes) b.checked = ex.inputs.includes(b.value);
  });
  // The envelope's upper bounds are the machine model's (the server checks them, this only shows them).
  get('/api/model').then((model) => {
    const p = (model && model.parameters) || {};
    const value = (v) => (v && typeof v === 'object' ? v.value : v);
    const iMax = value(p.drive_current_limit_a), yMax = value(p.backup_clearance_m);
    if (Number.isFinite(iMax)) curLimit.max = String(iMax);
    if (Number.isFinite(yMax)) dispLimit.max = String(+(yMax * 1e6).toPrecision(6));
    envelopeNote.textContent = `at most ${Number.isFinite(iMax) ? `${iMax} A (drive current limit)` : 'the drive current limit'}` +
      ` and ${Number.isFinite(yMax) ? `${fmt.um(yMax, 0)} µm (backup clearance)` : 'the backup clearance'}, model #${model && model.id}`;
  }).catch(() => { envelopeNote.textContent = 'at most the drive current limit and the backup clearance of the machine model'; });
  const planBody = () => {
    const body = { inputs: inputBoxes.filter(b => b.checked).map(b => b.value) };
    if (fMin.value !== '') body.f_min_hz = Number(fMin.value);
    if (fMax.value !== '') body.f_max_hz = Number(fMax.value);
    if (points.value !== '') body.points = Number(points.value);
    // µm → m by division (exact for decimal inputs, see step II).
    if (target.value !== '') body.target_displacement_m = Number(target.value) / 1e6;
    if (curCap.value !== '') body.current_amplitude_limit_a = Number(curCap.value);
    if (curLimit.value !== '') body.current_limit_a = Number(curLimit.value);
    if (dispLimit.value !== '') body.displacement_limit_m = Number(dispLimit.value) / 1e6;
    if (extra.value.trim() !== '') body.extra_frequencies_hz = extra.value.split(/[\s,;]+/).filter(Boolean).map(Number);
    if (refine.checked) body.refine_mode = true;
    return body;
  };

  // ---- state ----------------------------------------------------------------------------------------
  let runId = null;          // run shown (A)
  let progress = null;       // last progress object of run A
  let livePoints = [];       // finished points of run A (index order)
  let frfA = null;           // GET /api/runs/{A}/frf
  let frfB = null;           // compared run
  let lastProgressAt = 0;
  const running = () => progress && progress.status === 'running';

  const bar = progressBar();
  bar.node.id = 'ident-progress';
  const barText = bar.node.querySelector('.hint');
  barText.id = 'ident-progress-text';
  function showProgress(p) {
    lastProgressAt = performance.now();
    if (olderProgress(p, progress)) return;   // a late answer: the stream already told us more
    progress = p;
    const f = FINISHED.has(p.status) ? 1 : (p.fraction ?? 0);
    bar.set(f, progressText(p));
    bar.node.dataset.fraction = String(p.fraction ?? 0);
    bar.node.dataset.status = p.status || '';
    session.changed();   // start/abort guards depend on it
  }

  const start = opButton('Start identification', async () => {
    const r = await post('/api/identifications', planBody());
    await attach(r.run_id);
  }, { cls: 'primary', extra: () => {
    if (running()) return `identification #${runId} is running`;
    const s = session.rig && session.rig.state;
    return s === 'levitating' ? null : `rig is ${s || 'unknown'}, identification needs a levitating rotor`;
  } });
  start.querySelector('button').id = 'btn-ident-start';
  const abort = opButton('Abort', async () => { await post(`/api/identifications/${runId}/abort`, {}); },
    { cls: 'danger', extra: () => (running() ? null : 'no identification running') });
  abort.querySelector('button').id = 'btn-ident-abort';

  // ---- Bode plot ------------------------------------------------------------------------------------
  const outSel = el('select#bode-output', [...RADIAL, 'z'].map(n => el('option', { value: n }, n)));
  const inSel = el('select#bode-input', INPUTS.map(n => el('option', { value: n }, n)));
  const qtySel = el('select#bode-quantity',
    el('option', { value: 'G' }, 'plant G (indirect, with design model)'),
    el('option', { value: 'S_i' }, 'input sensitivity S_i (measured U/D)'),
    el('option', { value: 'live' }, 'live response Y/U per experiment'));
  const bode = bodePlot({ idPrefix: 'bode', slots: [
    { label: 'run A measured', color: '#4fb3ff', points: true },
    { label: 'run A design model', color: '#ffb14f', noCoherence: true },
    { label: 'run B measured', color: '#7ee787', points: true },
    { label: 'run B design model', color: '#f778ba', dash: [4, 3], noCoherence: true },
  ] });
  const bodeNote = el('p.hint#bode-note', '');
  let bodeDirty = true, raf = 0;
  const curvesOf = (frfAns, pts) => {
    const o = outSel.value, i = inSel.value;
    const q = qtySel.value;
    if (q === 'live' || !frfAns || !frfAns.frf) return { measured: liveCurve(pts, o, i), model: null, live: true };
    return { ...frfCurves(frfAns.frf, o, i, q), live: false };
  };
  function drawBode() {
    raf = requestAnimationFrame(drawBode);
    if (!bodeDirty) return;   // one redraw per animation frame at most, however fast points arrive
    bodeDirty = false;
    const a = curvesOf(frfA, livePoints);
    const b = frfB ? curvesOf(frfB, frfB.points || []) : { measured: null, model: null };
    bode.setCurves([a.measured, a.model, b.measured, b.model]);
    const n = a.measured ? a.measured.f_hz.length : 0;
    bodeNote.textContent = runId == null ? 'no identification run selected' :
      `${a.live ? `live Y_${outSel.value}/U_${inSel.value} of experiment ${inSel.value} (the plant matrix G needs all four radial experiments; it is estimated when the run ends)` :
        `${qtySel.value === 'G' ? 'G' : 'S_i'}[${outSel.value}, ${inSel.value}] from the stored estimate`} · ${n} points` +
      (frfB ? ` · compared with run #${frfB.run_id}` : '');
  }
  raf = requestAnimationFrame(drawBode);
  for (const s of [outSel, inSel, qtySel]) s.addEventListener('change', () => { bodeDirty = true; });

  // ---- results ---------------------------------------------------------------------------------------
  const results = el('div#ident-results', el('span.hint', 'no run selected'));
  const exports = el('div.row#ident-exports');
  // Back-offs: the envelope guard halved the amplitude near the abort envelope (docs/ident.md).
  const backoffs = () => livePoints.reduce((n, p) => n + (p.backoffs || 0), 0);
  const pointsText = () => `${livePoints.length} finished${frfA && frfA.frf ? ` · G at ${(frfA.frf.frequency_hz || []).length} frequencies` : ''}` +
    (backoffs() ? ` · ${backoffs()} back-offs near the envelope` : '');
  function renderResults() {
    const r = frfA;
    if (!r) { clear(results, el('span.hint', 'no run selected')); clear(exports); return; }
    const mode = r.mode;
    clear(results,
      el('dl.meta',
        el('dt', 'run'), el('dd', el('a', { href: `#/runs/${r.run_id}` }, `#${r.run_id}`), ` · ${r.status}${r.partial ? ' (partial)' : ''}`),
        el('dt', 'inputs'), el('dd', (r.inputs || []).join(', ') || '—'),
        el('dt', 'points'), el('dd#ident-points-done', pointsText()),
        el('dt', 'rig time / wall time'), el('dd', Number.isFinite(r.rig_time_s) ? `${r.rig_time_s.toFixed(1)} s / ${fmt.g(r.wall_time_s, 3)} s` : '—'),
        el('dt', 'first bending mode'), el('dd#ident-mode', mode ? (mode.found ? `${fmt.g(mode.frequency_hz, 5)} Hz, ζ = ${fmt.g(mode.damping_ratio, 3)}${mode.coarse_frequency_hz ? ` (coarse ${fmt.g(mode.coarse_frequency_hz, 4)} Hz)` : ''}` : `not found${mode.note ? ': ' + mode.note : ''}`) : 'estimated when the run ends')),
      isoViews(r.iso14839_3, r.iso14839_2),
      r.frf ? el('p', el('a#ident-retune-link', { href: `#/retune?run=${r.run_id}` }, 'Retune from this run →')) : null);
    const has = !!r.frf;
    clear(exports,
      has ? downloadButton('FRF as CSV', `/api/runs/${r.run_id}/frf?format=csv`, `frf-run-${r.run_id}.csv`, { id: 'btn-frf-csv' }) : null,
      has ? downloadButton('FRF as .mat', `/api/runs/${r.run_id}/frf?format=mat`, `frf-run-${r.run_id}.mat`, { id: 'btn-frf-mat' }) : null,
      has ? null : el('span.hint', 'exports exist once the estimate is stored (run ended)'));
  }

  // ---- run selection, live attach -----------------------------------------------------------------
  const runSel = el('select#ident-run');
  const cmpSel = el('select#ident-compare');
  async function fillRunLists() {
    const list = await identificationRuns();
    const opt = (r) => el('option', { value: String(r.id) }, `#${r.id} · ${r.status} · ${fmt.time(r.started)}`);
    runSel.replaceChildren(el('option', { value: '' }, '—'), ...list.map(opt));
    cmpSel.replaceChildren(el('option', { value: '' }, 'none'), ...list.map(opt));
    if (runId != null) runSel.value = String(runId);
    if (frfB) cmpSel.value = String(frfB.run_id);
    return list;
  }
  async function attach(id) {
    runId = id; livePoints = []; frfA = null; progress = null;
    if (id == null) { bodeDirty = true; renderResults(); return; }
    const [frf, prog] = await Promise.all([get(`/api/runs/${id}/frf`), get(`/api/identifications/${id}`)]);
    if (runId !== id) return;
    frfA = frf;
    // Points that arrived over the stream meanwhile are kept (the stored list may lag by one).
    livePoints = mergePoints(frf.points || [], livePoints);
    frf.points = livePoints;
    showProgress(prog);
    await fillRunLists();
    qtySel.value = frf.frf ? (qtySel.value === 'live' ? 'G' : qtySel.value) : 'live';
    bodeDirty = true;
    renderResults();
  }
  function mergePoints(a, b) {
    const byKey = new Map();
    for (const p of [...a, ...b]) byKey.set(`${p.input}@${Number(p.frequency_hz).toPrecision(9)}`, p);
    return [...byKey.values()];
  }
  runSel.addEventListener('change', () => attach(runSel.value ? Number(runSel.value) : null).catch(showProblem));
  cmpSel.addEventListener('change', async () => {
    try {
      frfB = cmpSel.value ? await get(`/api/runs/${Number(cmpSel.value)}/frf`) : null;
      if (frfB && frfB.frf && qtySel.value === 'live') qtySel.value = 'G';
      bodeDirty = true;
    } catch (e) { showProblem(e); }
  });

  const offs = [
    stream.on('ident_progress', (m) => {
      if (m.run_id === runId) showProgress(m);
      // A run started elsewhere (another tab, a script) is followed unless one is being watched.
      else if (!running() && m.status === 'running') attach(m.run_id).catch(showProblem);
    }),
    stream.on('ident_point', (m) => {
      if (m.run_id !== runId) return;
      livePoints.push(m);
      bodeDirty = true;
      if (frfA) frfA.points = livePoints;
      const done = document.getElementById('ident-points-done');
      if (done) done.textContent = pointsText();
    }),
    stream.on('ident_done', async (m) => {
      if (m.run_id !== runId) return;
      try { await attach(runId); } catch (e) { showProblem(e); }
    }),
  ];
  // Fallback when the stream is quiet (reconnecting, or a missed message): poll the job.
  let rereads = 0;
  const poll = setInterval(async () => {
    // Finished, but the stored estimate not loaded yet (a message missed while reconnecting): re-read.
    if (progress && FINISHED.has(progress.status) && progress.status !== 'failed' && frfA && !frfA.frf && rereads < 10) {
      rereads++;
      attach(runId).catch(showProblem);
      return;
    }
    if (!running() || performance.now() - lastProgressAt < 2000) return;
    try {
      const p = await get(`/api/identifications/${runId}`);
      showProgress(p);
      if (FINISHED.has(p.status)) await attach(runId);
    } catch (e) { showProblem(e); }
  }, 1000);

  main.append(
    el('div.grid2',
      el('div.card', el('h2', 'Step VI · Identification in levitation'),
        el('p.hint', 'Adaptive stepped sine on one input at a time, superposed on the control current; the plant G is estimated by the indirect closed-loop method (G = Y·U⁻¹ over the four radial experiments). Leaving the displacement or current envelope stops the excitation and keeps the rotor levitating. Empty fields take the server defaults; placeholders show the request example the API publishes (OpenAPI).'),
        form, el('div.row', start, abort), bar.node),
      el('div.card', el('h2', 'Result'), el('div.row', el('label', 'run A ', runSel), el('label', 'compare with run B ', cmpSel)), results, exports)),
    el('div.card', el('h2', 'Bode plot'),
      el('div.row', el('label', 'output ', outSel), el('label', 'input ', inSel), el('label', 'quantity ', qtySel)),
      bodeNote, bode.node));

  // Open the run asked for, else a running identification, else the newest one.
  const list = await fillRunLists();
  const wanted = query.get('run') ? Number(query.get('run')) : (list.find(r => r.status === 'running') || list[0] || {}).id;
  if (wanted != null) await attach(wanted).catch(showProblem);
  else renderResults();

  return () => { cancelAnimationFrame(raf); clearInterval(poll); offs.forEach(f => f()); bode.destroy(); };
}
