// Step IV: simulated lift-up from the backup bearings on the design model (server job), plotted as in
// the paper's Figs. 9–11, with the server's metrics and pass/fail. The run is stored by the server.
import { post } from '../api.js';
import { el, opButton, guardInputs, progressBar, clear } from '../ui.js';
import { traceFigures, metricsTable } from '../traces.js';
import { runJob } from './design.js';
import { gainsetPicker, clearanceFromModel } from './common.js';

export async function mount(main, _params, query) {
  const clearance = await clearanceFromModel();
  const { sel, list } = await gainsetPicker({ id: 'sim-gainset' });
  sel.dataset.field = 'gainset_id';
  if (query.get('gainset')) sel.value = query.get('gainset');
  else if (list.length && !sel.value) sel.value = String(list[0].id);
  const dur = el('input', { type: 'number', step: 'any', id: 'sim-duration', placeholder: 'server default', dataset: { field: 'duration_s' } });
  const bar = progressBar();
  const result = el('div#sim-result');
  let figs = null;
  const runBtn = opButton('Run simulated lift-up', async () => {
    const body = { gainset_id: Number(sel.value) };
    if (dur.value !== '') body.duration_s = Number(dur.value);
    const r = await runJob(bar, 'simulation', () => post('/api/simulations/liftup', body), '/api/simulations/liftup');
    if (figs) figs.destroy();
    figs = traceFigures(r.traces || {}, { clearance_m: clearance.value, idPrefix: 'sim' });
    clear(result,
      el('div.card', el('h2', `Run #${r.run_id}: metrics`, el('a', { href: `#/runs/${r.run_id}` }, 'open stored run')), metricsTable(r.metrics, r.passed),
        el('p.hint', 'Plots show the traces returned with the job (decimated by the server); the stored run has the full-rate data.')),
      figs.node);
  }, { cls: 'primary', extra: () => sel.value ? null : 'no gain set: design one in step II first' });
  runBtn.querySelector('button').id = 'btn-simulate';
  const fields = el('div.row', el('label', 'gain set ', sel), el('label', 'duration ', dur, ' s'));
  guardInputs(fields, [sel, dur]);
  main.append(
    el('div.card', el('h2', 'Step IV · Simulated lift-up'),
      el('p.hint', 'The rotor starts on the backup bearings; the controller is enabled and lifts it to the centre. Compare with Fig. 9 a), c) and Figs. 10–11 a), b) of the paper.'),
      fields, runBtn, bar.node),
    result);
  return () => { if (figs) figs.destroy(); };
}
