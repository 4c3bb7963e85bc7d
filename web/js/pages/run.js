// One stored run: metadata, metrics, traces (server-side min/max decimation to about half the window
// width in points; drag to zoom within them), orbit, CSV export.
import { get, qs, request } from '../api.js';
import { el, clear, fmt, showProblem, opButton } from '../ui.js';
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

export async function mount(main, params) {
  const id = Number(params[0]);
  const run = await get(`/api/runs/${id}`);
  const clearance = await clearanceFromModel();
  const chNames = (run.channels || []).map(c => c.name ?? c);
  const cur = currentKeys(chNames);
  const wanted = ['x_d_m', 'y_d_m', 'x_nd_m', 'y_nd_m', ...cur.d, ...cur.nd].filter(n => chNames.length === 0 || chNames.includes(n));
  const figsHost = el('div#run-figures', el('span.hint', 'loading samples…'));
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
          el('dt', 'status detail'), el('dd', run.status_detail || '—'),
          el('dt', 'parent run'), el('dd', run.parent_run_id != null ? el('a', { href: `#/runs/${run.parent_run_id}` }, `#${run.parent_run_id}`) : '—'),
          el('dt', 'software'), el('dd', run.software_version || '—'),
          el('dt', 'channels'), el('dd', chNames.join(', ') || '—')),
        el('div.row', exportBtn, run.sample_count ? matBtn : null, run.sample_count && run.status !== 'running' ? deleteBtn : null),
        run.metrics && run.metrics.samples_deleted
          ? el('p.hint#run-samples-deleted', `${run.metrics.samples_deleted.samples} samples deleted by ${run.metrics.samples_deleted.by}`) : null),
      el('div.card', el('h2', 'Metrics'), kindLinks(run),
        run.kind === 'rotation' && run.metrics && run.metrics.sync_amplitude_m ? rotationMetricsView(run.metrics) : null,
        run.metrics && Object.keys(run.metrics).length ? metricsTable(run.metrics, run.passed) : el('span.hint', 'no metrics for this run'))),
    figsHost);
  if (run.channels && run.channels.length === 0) {
    // e.g. an identification run: its full-rate samples are in the parent (lift-up) recording.
    clear(figsHost, el('p.hint', 'no samples stored with this run', run.parent_run_id != null ? ['; the recording is in ', el('a', { href: `#/runs/${run.parent_run_id}` }, `run #${run.parent_run_id}`)] : ''));
    return null;
  }
  try {
    const maxPoints = Math.max(400, Math.floor(window.innerWidth / 2));
    const fetchRange = (from, to) => get(`/api/runs/${id}/samples` + qs({ channels: wanted.join(','), max_points: maxPoints, from, to }));
    const describe = (ans, cols) => `${ans.samples_in_range ?? cols.t_s.length} samples in range; ${cols.t_s.length} points drawn${ans.decimated ? ` (server min/max decimation, ${fmt.ms(ans.bucket_s, 2)} ms buckets)` : ' (full rate)'} — drag to zoom (re-read from the server), double-click to reset`;
    const ans = await fetchRange();
    const cols = samplesToColumns(ans);
    const note = el('p.hint#run-points', describe(ans, cols));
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
          } catch (e) { showProblem(e); }
        }, 120);
      },
    });
    clear(figsHost, note, figs.node);
  } catch (e) { clear(figsHost); showProblem(e); }
  return () => { if (figs) figs.destroy(); };
}
