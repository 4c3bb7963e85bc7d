// Step VI: identification in full levitation (docs/api.md "Identification, retune, rotation").
// Plan form → POST /api/identifications; progress (bar, time left) from ident_progress messages (and
// GET /api/identifications/{id} when the stream is quiet); a Bode plot of the selected element that
// builds up live from ident_point messages and, once the run has ended, shows the stored indirect
// estimate G with the design model overlaid; the first bending mode and the ISO 14839-3 / 14839-2
// zones as the server evaluated them; a second stored run can be overlaid; FRF export as CSV and .mat.
import { get, post } from '../api.js';
import { el, opButton, progressBar, clear, showProblem, fmt } from '../ui.js';
import { session } from '../session.js';
import { stream } from '../stream.js';
import { bodePlot } from '../bode.js';
import { RADIAL, INPUTS, FINISHED, liveCurve, frfCurves, progressText, olderProgress } from '../ident_data.js';
import { identificationRuns, isoViews } from '../ident_widgets.js';
import { identPlanForm } from './ident_plan_form.js';
import { downloadButton } from './common.js';

export async function mount(main, _params, query) {
  const plan = identPlanForm();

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
    const r = await post('/api/identifications', plan.body());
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
        r.method ? el('dt', 'method') : null, r.method ? el('dd#ident-method-used', r.method.replace('_', ' ')) : null,
        el('dt', 'inputs'), el('dd', (r.inputs || []).join(', ') || '—'),
        el('dt', 'points'), el('dd#ident-points-done', pointsText()),
        el('dt', 'rig time / wall time'), el('dd', Number.isFinite(r.rig_time_s) ? `${r.rig_time_s.toFixed(1)} s / ${fmt.g(r.wall_time_s, 3)} s` : '—'),
        el('dt', 'first bending mode'), el('dd#ident-mode', mode ? (mode.found ? `${fmt.g(mode.frequency_hz, 5)} Hz, ζ = ${fmt.g(mode.damping_ratio, 3)}${mode.coarse_frequency_hz ? ` (coarse ${fmt.g(mode.coarse_frequency_hz, 4)} Hz)` : ''}` : `not found${mode.note ? ': ' + mode.note : ''}`) : 'estimated when the run ends')),
      isoViews(r.iso14839_3, r.iso14839_2),
      // A multisine's check of the unexcited lines (docs/ident.md): whether G is the linear plant.
      r.nonlinear_distortion ? el('p#ident-distortion', el('b', 'Nonlinear distortion: '), r.nonlinear_distortion.summary || '—') : null,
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
        el('p.hint', 'An excitation superposed on the control current (a multisine on the four radial inputs at once, or an adaptive stepped sine on one input at a time, where the server offers both); the plant G is estimated by the indirect closed-loop method (G = Y·U⁻¹ over the four radial experiments). Leaving the displacement or current envelope stops the excitation and keeps the rotor levitating. Empty fields take the server defaults; placeholders show the request example the API publishes (OpenAPI).'),
        plan.node, el('div.row', start, abort), bar.node),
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
