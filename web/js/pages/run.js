// One stored run: metadata, metrics, traces (server-side min/max decimation to about half the window
// width in points; drag to zoom within them), orbit, CSV export.
import { get, request, qs } from '../api.js';
import { el, clear, fmt, showProblem } from '../ui.js';
import { traceFigures, metricsTable, currentKeys } from '../traces.js';
import { clearanceFromModel } from './common.js';

/** samples answer → columns {t_s: [], name: []}; decimated buckets become min/max pairs. */
export function samplesToColumns(ans) {
  const names = ans.channels || [];
  const cols = Object.fromEntries(names.map(n => [n, []]));
  const tName = names.find(n => n === 't_s' || n === 'time_s') || names[0];
  if (ans.decimated) {
    const data = names.filter(n => n !== tName);
    for (const b of ans.buckets || []) {
      // Each bucket gives min and max per channel; plot both at the bucket time so peaks survive.
      const t = b.t_s ?? b.t;
      const dt = b.dt_s ?? 0;
      cols[tName].push(t, t + (dt ? dt / 2 : 1e-9));
      data.forEach((n, i) => { cols[n].push(b.min[i], b.max[i]); });
    }
  } else {
    for (const row of ans.rows || []) names.forEach((n, i) => cols[n].push(row[i]));
  }
  cols.t_s = cols[tName];
  return cols;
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
  const exportBtn = el('button', { type: 'button', id: 'btn-export', onclick: async () => {
    try {
      const res = await request('GET', `/api/runs/${id}/export?format=csv`, undefined, { raw: true });
      const blob = await res.blob();
      const a = el('a', { href: URL.createObjectURL(blob), download: `run-${id}.csv` });
      document.body.append(a); a.click(); a.remove();
      setTimeout(() => URL.revokeObjectURL(a.href), 10000);
    } catch (e) { showProblem(e); }
  } }, 'Export CSV');
  main.append(
    el('div.grid2',
      el('div.card', el('h2', `Run #${run.id}`, el('span.hint', `${run.kind} · ${run.status}`)),
        el('dl.meta#run-meta',
          el('dt', 'kind'), el('dd', run.kind), el('dt', 'status'), el('dd', run.status),
          el('dt', 'started'), el('dd', fmt.time(run.started)), el('dt', 'ended'), el('dd', fmt.time(run.ended)),
          el('dt', 'gain set'), el('dd', run.gainset_id != null ? el('a', { href: `#/gainsets/${run.gainset_id}` }, `#${run.gainset_id}`) : '—'),
          el('dt', 'model'), el('dd', run.model_id != null ? `#${run.model_id}` : '—'),
          el('dt', 'sample rate'), el('dd', run.sample_rate_hz ? `${run.sample_rate_hz} Hz` : '—'),
          el('dt', 'software'), el('dd', run.software_version || '—'),
          el('dt', 'channels'), el('dd', chNames.join(', ') || '—')),
        el('div.row', exportBtn)),
      el('div.card', el('h2', 'Metrics'), run.metrics && Object.keys(run.metrics).length ? metricsTable(run.metrics, run.passed) : el('span.hint', 'no metrics for this run'))),
    figsHost);
  try {
    const maxPoints = Math.max(400, Math.floor(window.innerWidth / 2));
    const ans = await get(`/api/runs/${id}/samples` + qs({ channels: wanted.join(','), max_points: maxPoints }));
    const cols = samplesToColumns(ans);
    figs = traceFigures(cols, { clearance_m: clearance.value, idPrefix: 'run' });
    clear(figsHost, el('p.hint', `${cols.t_s.length} points${ans.decimated ? ' (server min/max decimation)' : ' (full rate)'}`), figs.node);
  } catch (e) { clear(figsHost); showProblem(e); }
  return () => { if (figs) figs.destroy(); };
}
