// The plan form of step VI (the request of POST /api/identifications): the excitation method, inputs,
// band, points, target amplitude, current cap, the abort envelope and extra frequencies. Empty fields
// take the server's defaults; the placeholders show the request example the API publishes (OpenAPI),
// the envelope's upper bounds are the machine model's. Operator-only (guarded inputs).
//
// The method selector shows only when the API's request example has a `method`: a multisine excites
// the four radial inputs at once (the server refuses any other input set, naming `inputs`), so with
// it the input checkboxes give way to that fixed set; a stepped sine takes any subset.
import { get } from '../api.js';
import { el, guardInputs, fmt } from '../ui.js';
import { INPUTS, RADIAL } from '../ident_data.js';
import { apiRequestExample } from './common.js';

function numberInput(id, field, { step = 'any', min, max, placeholder = 'server default' } = {}) {
  return el('input', { type: 'number', step, min, max, id, placeholder, dataset: { field } });
}

/** Returns {node, body()}: the form and the request body it describes. */
export function identPlanForm() {
  const method = el('select', { id: 'ident-method', dataset: { field: 'method' } },
    el('option', { value: 'multisine' }, 'multisine (all four radial inputs at once)'),
    el('option', { value: 'stepped_sine' }, 'stepped sine (one input, one frequency at a time)'));
  const methodRow = el('div.row', { hidden: true }, el('label', 'method ', method));
  const multisine = () => !methodRow.hidden && method.value === 'multisine';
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
  const inputsRow = el('div.row', el('span', 'inputs'), INPUTS.map((n, k) => el('label', inputBoxes[k], ` ${n}`)));
  const fixedInputs = el('div.row#ident-inputs-fixed', { hidden: true }, el('span', 'inputs'), el('span.mono', RADIAL.join(', ')),
    el('span.hint', 'excited together, each with its own orthogonal sign pattern'));
  const showMethod = () => { inputsRow.hidden = multisine(); fixedInputs.hidden = !multisine(); };
  method.addEventListener('change', showMethod);
  const node = el('div', methodRow, inputsRow, fixedInputs,
    el('div.row', el('label', 'band ', fMin, ' – ', fMax, ' Hz'), el('label', 'points per input ', points)),
    el('div.row', el('label', 'target |y| ', target, ' µm'), el('label', 'current amplitude cap ', curCap, ' A')),
    el('div.row', el('span', 'abort envelope'), el('label', 'current demand ', curLimit, ' A'),
      el('label', 'displacement ', dispLimit, ' µm'), envelopeNote),
    el('div.row', el('label', 'extra frequencies ', extra, ' Hz'), el('label', refine, ' refine around the mode (second pass)')));
  guardInputs(node, [method, ...inputBoxes, fMin, fMax, points, target, curCap, curLimit, dispLimit, extra, refine]);
  // Defaults shown as placeholders come from the request example the API publishes (OpenAPI).
  apiRequestExample('/api/identifications').then((ex) => {
    if (!ex) return;
    const ph = (input, v, scale = 1) => { if (Number.isFinite(v)) input.placeholder = String(+(v * scale).toPrecision(6)); };
    ph(fMin, ex.f_min_hz); ph(fMax, ex.f_max_hz); ph(points, ex.points); ph(target, ex.target_displacement_m, 1e6); ph(curCap, ex.current_amplitude_limit_a);
    ph(curLimit, ex.current_limit_a); ph(dispLimit, ex.displacement_limit_m, 1e6);
    if (Array.isArray(ex.inputs)) for (const b of inputBoxes) b.checked = ex.inputs.includes(b.value);
    if (typeof ex.method === 'string' && [...method.options].some(o => o.value === ex.method)) {
      method.value = ex.method; methodRow.hidden = false; showMethod();
    }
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
  const body = () => {
    const body = multisine() ? { method: 'multisine', inputs: [...RADIAL] }
      : { ...(methodRow.hidden ? {} : { method: method.value }), inputs: inputBoxes.filter(b => b.checked).map(b => b.value) };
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
  return { node, body };
}
