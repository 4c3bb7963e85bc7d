// One stored run: metadata, what it keeps of its samples (and Pin / Unpin), metrics, traces
// (server-side min/max decimation to about half the window width in points; drag to zoom within
// them; an evicted run draws from its permanent summary), orbit, CSV export.
import { get, post, qs, request } from '../api.js';
import { el, clear, fmt, showProblem, opButton, refreshGuards } from '../ui.js';
import { samplesState, bytesText } from '../storage.js';
import { stream } from '../stream.js';
import { traceFigures, metricsTable, currentKeys } from '../traces.js';
import { clearanceFromModel, downloadButton } from './common.js';
import { rotationMetricsView } from './rotation.js';

/**
 * GET /api/runs/{id}/samples answer → columns {t_s: [], <name>: []}. The server sends
 * {channels:[{name,unit}], t_s:[...], decimated, values:[ch][k]} raw, or, decimated,
 * {t_s: bucket starts, bucket_s, min:[ch][b], max:[ch][b]}; a bucket becomes a min and a max point
 * (at its start and middle), so a one-sample spike stays visible at any zoom.
 */
export function samplesToColumns(ans) {
  const names = (ans.channels || []).map(c => (typeof c === 'string' ? c : c.name));
  const t = ans.t_s || [];
  const cols = { t_s: [] };
  names.forEach(n => { cols[n] = []; });
  if (ans.decimated) {
    const half = (ans.bucket_s || 0) / 2;
    t.forEach((tb, b) => {
      cols.t_s.push(tb, tb + (half || 1e-9));
      names.forEach((n, c) => { cols[n].push(ans.min[c][b], ans.max[c][b]); });
    });
  } else {
    cols.t_s = t.slice();
    names.forEach((n, c) => { cols[n] = (ans.values[c] || []).slice(); });
  }
  return cols;
}

/** Where a run of this kind is viewed in full (identification → step VI, retune → retune page). */
function kindLinks(run) {
  if (run.kind === 'identification') return el('p', el('a#run-open-frf', { href: `#/step/6?run=${run.id}` }, 'Open its FRF (Bode plot, zones, exports) in step VI →'));
  if (run.kind === 'retune') return el('p', el('a', { href: '#/retune' }, 'Retune page (stored retunes) →'));
  return null;
}

/**
 * The run's samples state, pin and what happened to its samples, kept current: `show(run)` takes a
 * newer answer for the run (GET /api/runs/{id} or the pin's answer). Answers are ordered by when
 * their request was sent; an older one never replaces a newer one.
 */
function storageView(id, first) {
  const state = el('dd#run-samples-state');
  const pinned = el('dd#run-pinned');
  const notes = el('div#run-storage-notes');
  let run = first;
  let asked = 0, shown = 0;
  async function ask(request) {
    const n = ++asked;
    const answer = await request();
    if (n < shown) return;
    shown = n;
    show(answer);
  }
  const keepsSamples = (r) => r.samples === 'full' || r.samples === 'decimated' || (r.samples == null && r.sample_count > 0);
  const pinBtn = opButton('Pin', () => ask(() => post(`/api/runs/${id}/pin`, {})), {
    kind: 'operator', title: 'operator role: a pinned run\'s samples are never evicted',
    extra: () => (run.pinned ? 'pinned' : keepsSamples(run) ? null : 'no samples to pin (its min/max summary is kept for ever)') });
  const unpinBtn = opButton('Unpin', () => ask(() => request('DELETE', `/api/runs/${id}/pin`)), {
    kind: 'operator', title: 'operator role: once ended, an unpinned run\'s samples may be evicted (oldest first)',
    extra: () => (run.pinned ? null : 'not pinned') });
  pinBtn.firstChild.id = 'run-pin'; unpinBtn.firstChild.id = 'run-unpin';
  function show(r) {
    run = r;
    const s = samplesState(r);
    state.dataset.samples = s.state;
    state.textContent = s.text;
    pinned.dataset.pinned = String(!!r.pinned);
    clear(pinned, r.pinned ? el('span.pinned', 'pinned (never evicted)') : 'no');
    const st = r.storage || {};
    const lines = [];
    if (st.evicted) lines.push(el('p.hint#run-evicted', `Full-rate samples evicted ${fmt.time(st.evicted.time_ns / 1e6)} (${bytesText(st.evicted.bytes)}, ${st.evicted.samples} samples) to keep the storage budget; the plots draw from its permanent min/max summary (${st.evicted.summary_buckets} buckets).`));
    if (st.deleted) lines.push(el('p.hint', `Samples deleted ${fmt.time(st.deleted.time_ns / 1e6)} by ${st.deleted.by}; the plots draw from its permanent min/max summary.`));
    if (st.recording_stopped) lines.push(el('p.fail#run-recording-stopped', `Recording stopped at sample ${st.recording_stopped.at_sample}: ${st.recording_stopped.reason}`));
    clear(notes, lines);
    queueMicrotask(refreshGuards);
  }
  const off = stream.on('event', (e) => {
    if (e && e.kind === 'storage' && (e.run_id === id || (e.details && e.details.run_id === id))) ask(() => get(`/api/runs/${id}`)).catch(showProblem);
  });
  show(first);
  return { state, pinned, notes, buttons: el('span', pinBtn, ' ', unpinBtn), destroy: off };
}

export async function mount(main, params) {
  const id = Number(params[0]);
  const run = await get(`/api/runs/${id}`);
  const clearance = await clearanceFromModel();
  const chNames = (run.channels || []).map(c => c.name ?? c);
  const cur = currentKeys(chNames);
  const wanted = ['x_d_m', 'y_d_m', 'x_nd_m', 'y_nd_m', ...cur.d, ...cur.nd].filter(n => chNames.length === 0 || chNames.includes(n));
  const figsHost = el('div#run-figures', el('span.hint', 'loading samples…'));
  const store = storageView(id, run);
  let figs = null;
  const exportBtn = downloadButton('Export CSV', `/api/runs/${id}/export?format=csv`, `run-${id}.csv`, { id: 'btn-export' });
  // .mat of the time window the plots show (the server takes at most 25 s at 20 kHz and says so).
  let view = {};
  // Frees the bulk of the database (a full identification records ~0.8 GB); the run record stays.
  const deleteBtn = opButton('Delete samples…', async () => {
    if (!window.confirm(`Delete the ${run.sample_count} stored samples of run #${id}? The run, its metrics, FRF and events stay. This cannot be undone.`)) return;
    const ans = await request('DELETE', `/api/runs/${id}/samples`);
    deleteBtn.remove();
    matBtn.remove();
    clear(figsHost, el('p.hint#run-samples-deleted', `${ans.samples_deleted} samples deleted; the run record stays`));
  }, { kind: 'operator', title: 'operator role; the run must have ended' });
  const matBtn = downloadButton('Export .mat (window shown)', () => `/api/runs/${id}/export` + qs({ format: 'mat', from: view.from, to: view.to }),
    () => `run-${id}${view.from != null ? `-${view.from.toFixed(3)}s` : ''}.mat`, { id: 'btn-export-mat' });
  main.append(
    el('div.grid2',
      el('div.card', el('h2', `Run #${run.id}`, el('span.hint', `${run.kind} · ${run.status}`)),
        el('dl.meta#run-meta',
          el('dt', 'kind'), el('dd', run.kind), el('dt', 'status'), el('dd', run.status),
          el('dt', 'started'), el('dd', fmt.time(run.started)), el('dt', 'ended'), el('dd', fmt.time(run.ended)),
          el('dt', 'gain set'), el('dd', run.gainset_id != null ? el('a', { href: `#/gainsets/${run.gainset_id}` }, `#${run.gainset_id}`) : '—'),
          el('dt', 'model'), el('dd', run.model_id != null ? `#${run.model_id}` : '—'),
          el('dt', 'sample rate'), el('dd', run.sample_rate_hz ? `${run.sample_rate_hz} Hz` : '—'),
          el('dt', 'samples'), el('dd', run.sample_count != null ? `${run.sample_count} in ${run.chunk_count ?? '?'} chunks` : '—'),
          el('dt', 'stored'), store.state, el('dt', 'pinned'), store.pinned,
          el('dt', 'status detail'), el('dd', run.status_detail || '—'),
          el('dt', 'parent run'), el('dd', run.parent_run_id != null ? el('a', { href: `#/runs/${run.parent_run_id}` }, `#${run.parent_run_id}`) : '—'),
          el('dt', 'software'), el('dd', run.software_version || '—'),
          el('dt', 'channels'), el('dd', chNames.join(', ') || '—')),
        store.notes,
        el('div.row', run.samples == null || run.samples === 'full' ? exportBtn : null, run.sample_count ? matBtn : null, run.sample_count && run.status !== 'running' ? deleteBtn : null, store.buttons),
        run.metrics && run.metrics.samples_deleted
          ? el('p.hint#run-samples-deleted', `${run.metrics.samples_deleted.samples} samples deleted by ${run.metrics.samples_deleted.by}`) : null),
      el('div.card', el('h2', 'Metrics'), kindLinks(run),
        run.kind === 'rotation' && run.metrics && run.metrics.sync_amplitude_m ? rotationMetricsView(run.metrics) : null,
        run.metrics && Object.keys(run.metrics).length ? metricsTable(run.metrics, run.passed) : el('span.hint', 'no metrics for this run'))),
    figsHost);
  if (run.channels && run.channels.length === 0) {
    // e.g. an identification run: its full-rate samples are in the parent (lift-up) recording.
    clear(figsHost, el('p.hint', 'no samples stored with this run', run.parent_run_id != null ? ['; the recording is in ', el('a', { href: `#/runs/${run.parent_run_id}` }, `run #${run.parent_run_id}`)] : ''));
    return store.destroy;
  }
  try {
    const maxPoints = Math.max(400, Math.floor(window.innerWidth / 2));
    const fetchRange = (from, to) => get(`/api/runs/${id}/samples` + qs({ channels: wanted.join(','), max_points: maxPoints, from, to }));
    const source = (ans) => (ans.source === 'summary' ? ` from the run's permanent min/max summary (its full-rate samples are gone; resolution ${fmt.ms(ans.resolution_s, 1)} ms)`
      : ans.source === 'decimated' ? ` from the decimated recording (resolution ${fmt.ms(ans.resolution_s, 1)} ms)` : '');
    const describe = (ans, cols) => `${ans.samples_in_range ?? cols.t_s.length} samples in range; ${cols.t_s.length} points drawn${ans.decimated ? ` (server min/max decimation, ${fmt.ms(ans.bucket_s, 2)} ms buckets)` : ' (full rate)'}${source(ans)} — drag to zoom (re-read from the server), double-click to reset`;
    const ans = await fetchRange();
    const cols = samplesToColumns(ans);
    const note = el('p.hint#run-points', { dataset: { source: ans.source || 'samples' } }, describe(ans, cols));
    let pending = 0;
    figs = traceFigures(cols, {
      clearance_m: clearance.value, idPrefix: 'run',
      onRange: (from, to) => {
        view = { from: Math.max(0, from), to };
        const ticket = ++pending;
        // A short pause lets the four synchronised panels settle before one request goes out.
        setTimeout(async () => {
          if (ticket !== pending) return;
          try {
            const a = await fetchRange(Math.max(0, from), to);
            if (ticket !== pending) return;
            const c = samplesToColumns(a);
            figs.update(c);
            note.textContent = describe(a, c);
            note.dataset.source = a.source || 'samples';
          } catch (e) { showProblem(e); }
        }, 120);
      },
    });
    clear(figsHost, note, figs.node);
  } catch (e) { clear(figsHost); showProblem(e); }
  return () => { store.destroy(); if (figs) figs.destroy(); };
}
