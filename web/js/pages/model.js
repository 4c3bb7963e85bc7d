// Step I: the model's parameters with provenance (measured / FEM / assumed), editable (PUT /api/model
// stores a new version), and the resulting open-loop poles and matrices as the server computed them.
import { get, put } from '../api.js';
import { el, opButton, guardInputs, showProblem, matrixView, fmt, cplx, clear } from '../ui.js';

// A parameter leaf is either a bare value or {"value", "unit", "source", "note"} (config/machine.json).
const isLeaf = (v) => v && typeof v === 'object' && !Array.isArray(v) && 'value' in v;
function flatten(obj, prefix = '', out = []) {
  for (const [k, v] of Object.entries(obj || {})) {
    const path = prefix ? `${prefix}.${k}` : k;
    if (isLeaf(v)) out.push({ path, key: k, value: v.value, unit: v.unit, source: v.source, note: v.note, leaf: true });
    else if (v && typeof v === 'object' && !Array.isArray(v)) flatten(v, path, out);
    else out.push({ path, key: k, value: v });
  }
  return out;
}
function setPath(obj, path, value) {
  const parts = path.split('.');
  let o = obj;
  for (const p of parts.slice(0, -1)) o = o[p];
  const last = parts[parts.length - 1];
  if (isLeaf(o[last])) o[last].value = value; else o[last] = value;
}
function unitOf(key) {
  const m = key.match(/_(kg_m2|kgm2|kg|m|mm|a|n_per_a|n_per_m|ohm|h|s|hz|rad_s|rad|rpm|w|v)$/i);
  const units = { kg: 'kg', kg_m2: 'kg·m²', kgm2: 'kg·m²', m: 'm', mm: 'mm', a: 'A', n_per_a: 'N/A', n_per_m: 'N/m', ohm: 'Ω', h: 'H', s: 's', hz: 'Hz', rad_s: 'rad/s', rad: 'rad', rpm: 'r/min', w: 'W', v: 'V' };
  return m ? units[m[1].toLowerCase()] : '';
}
/** {source, note} of a parameter: the server's flat provenance map first, else the leaf's own. */
function provenanceOf(prov, row) {
  const p = prov && (prov[row.path] || prov[row.key]);
  if (p) return typeof p === 'string' ? { source: p, note: row.note } : { ...p, note: p.note ?? row.note };
  return row.source ? { source: row.source, note: row.note } : null;
}

export async function mount(main) {
  const modelBox = el('div.card');
  const poleBox = el('div.card');
  main.append(el('div.model-grid', modelBox, poleBox));
  let model = await get('/api/model');

  function render() {
    const rows = flatten(model.parameters);
    const inputs = [];
    const tbody = el('tbody');
    for (const r of rows) {
      const prov = provenanceOf(model.provenance, r);
      if (r.key === 'description' && typeof r.value === 'string') continue;
      let input;
      if (typeof r.value === 'number') {
        input = el('input', { type: 'number', step: 'any', value: String(r.value), dataset: { path: r.path, field: r.path } });
        input.addEventListener('input', () => input.classList.toggle('changed', Number(input.value) !== r.value));
        inputs.push(input);
      } else {
        input = el('span.mono', Array.isArray(r.value) ? JSON.stringify(r.value) : String(r.value));
      }
      const src = prov ? String(prov.source) : '';
      tbody.append(el('tr', { title: prov && prov.note ? prov.note : '' }, el('td.mono', r.path), el('td', input), el('td.unit', r.unit || unitOf(r.key)),
        el('td', prov ? el('span.pill.' + src.toLowerCase().replace(/[^a-z]/g, ''), src) : el('span.hint', '—')),
        el('td.hint.note', prov && prov.note ? prov.note : '')));
    }
    const result = el('div');
    const save = opButton('Store as new model version', async () => {
      const params = structuredClone(model.parameters);
      for (const i of inputs) {
        if (i.value.trim() === '' || !Number.isFinite(Number(i.value))) throw new Error(`${i.dataset.path}: not a number (${i.value})`);
        setPath(params, i.dataset.path, Number(i.value));
      }
      const created = await put('/api/model', params);
      model = created && created.parameters ? created : await get('/api/model');
      render();
      modelBox.prepend(el('div.notice', `Stored model version #${model.id}.`));
    }, { cls: 'primary' });
    save.querySelector('button').id = 'btn-store-model';
    const reset = el('button', { type: 'button', onclick: render }, 'Discard edits');
    const table = el('table', el('thead', el('tr', el('th', 'parameter'), el('th', 'value (SI)'), el('th', 'unit'), el('th', 'provenance'), el('th', 'note'))), tbody);
    const controls = el('div.row', save, reset);
    guardInputs(controls, inputs);
    clear(modelBox, el('h2', 'Step I · Model parameters', el('span.hint', `model #${model.id}${model.version != null ? ` v${model.version}` : ''}${model.name ? ` ${model.name}` : ''} · ${fmt.time(model.created)}${model.in_use ? ' · in use (immutable)' : ''}`)),
      el('p.hint', 'Edits are stored by the server as a new, immutable model version; the design steps use the current version.'),
      el('div.scroll.tall', table), controls, result);
    renderPoles();
  }

  function renderPoles() {
    const poles = (model.open_loop_poles || []).map(cplx).sort((a, b) => b.re - a.re);
    const ts = model.discrete && model.discrete.sample_time_s;
    clear(poleBox, el('h2', 'Open-loop poles', el('span.hint', 'continuous, from the server')),
      el('table#open-loop-poles', el('thead', el('tr', el('th.num', 'Re (rad/s)'), el('th.num', 'Im (rad/s)'), el('th.num', '|s| (Hz)'), el('th', ''))),
        el('tbody', poles.map(p => el('tr', el('td.num', p.re.toFixed(2)), el('td.num', p.im.toFixed(2)),
          el('td.num', (Math.hypot(p.re, p.im) / (2 * Math.PI)).toFixed(2)), el('td', p.re > 1e-9 ? el('span.fail', 'unstable') : ''))))),
      ts ? el('p.hint', `Sample time T_s = ${(ts * 1e6).toFixed(1)} µs`) : null,
      model.gravity_holding_current_a ? el('p.hint', `Gravity holding current: D-end ${fmt.a(model.gravity_holding_current_a.drive_end)} A, ND-end ${fmt.a(model.gravity_holding_current_a.non_drive_end)} A`) : null,
      model.continuous && model.continuous.state_order ? el('p.hint', `State order: ${model.continuous.state_order}`) : null,
      ...[['continuous', 'A'], ['continuous', 'B'], ['continuous', 'C'], ['discrete', 'Phi'], ['discrete', 'Gamma']]
        .filter(([g, m]) => model[g] && model[g][m])
        .map(([g, m]) => el('details', el('summary', `${m} (${g}, ${model[g][m].length}×${(model[g][m][0] || []).length})`), matrixView(model[g][m]))));
  }
  try { render(); } catch (e) { showProblem(e); }
}
