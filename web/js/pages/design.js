// Steps II–III: controller + observer design. LQR (Bryson weights m_n, u_max, integral weight) or
// pole placement (a pole set; the paper's initial choice one click away). Shows the stored gain set:
// z-plane map of closed-loop and observer poles, and K, K_I, L.
import { get, post } from '../api.js';
import { el, opButton, guardInputs, matrixView, progressBar, cplx, fmtCplx, clear, fmt } from '../ui.js';
import { stream } from '../stream.js';
import { zPlane } from '../plots.js';

/** Gain-set view shared with the gain-set pages. */
export function gainsetView(g, { title, openLoop } = {}) {
  const zp = zPlane({ title: 'z-plane: closed-loop ×, observer ○' + (openLoop ? ', open-loop +' : '') });
  const groups = [
    { label: 'closed loop', poles: (g.closed_loop_poles || []).map(cplx), marker: 'x', color: '#4fb3ff' },
    { label: 'observer', poles: (g.observer_poles || []).map(cplx), marker: 'o', color: '#ffb14f' },
  ];
  queueMicrotask(() => zp.draw(groups));
  const inputs = g.inputs || {};
  if (openLoop && openLoop.length) groups.push({ label: 'open loop (design model)', poles: openLoop.map(cplx), marker: '+', color: '#f85149' });
  return el('div.grid2',
    el('div.card',
      el('h2', title || `Gain set #${g.id}`, el('span.hint', `${g.method} · model #${g.model_id} · ${fmt.time(g.created)}`)),
      el('dl.meta',
        el('dt', 'stable'), el('dd', { id: 'gainset-stable' }, g.stable ? el('span.pass', 'yes') : el('span.fail', 'NO')),
        el('dt', 'name'), el('dd', g.name ? `${g.name}${g.version != null ? ' v' + g.version : ''}` : '—'),
        el('dt', 'active'), el('dd', g.active ? 'yes (on the rig)' : 'no'),
        ...Object.entries(g.verdict || {}).flatMap(([k, v]) => [el('dt', k), el('dd', typeof v === 'number' ? fmt.g(v, 6) : String(v))]),
        ...Object.entries(inputs).flatMap(([k, v]) => [el('dt', k), el('dd', k === 'm_n' && typeof v === 'number' ? `${fmt.um(v)} µm` :
          k === 'poles' && Array.isArray(v) ? `${v.length} poles, first ${fmtCplx(v[0])}` : typeof v === 'object' ? JSON.stringify(v) : String(v))])),
      zp.node),
    el('div.card', el('h2', 'Gain matrices'),
      el('h3', `K (state feedback${g.K ? `, ${g.K.length}×${(g.K[0] || []).length}` : ''})`), matrixView(g.K),
      el('h3', `K_I (integrator${g.K_I ? `, ${g.K_I.length}×${(g.K_I[0] || []).length}` : ''})`), matrixView(g.K_I),
      el('h3', `L (observer${g.L ? `, ${g.L.length}×${(g.L[0] || []).length}` : ''})`), matrixView(g.L),
      el('details', el('summary', 'closed-loop and observer poles (list)'),
        el('div.scroll', el('table', el('thead', el('tr', el('th', 'closed loop'), el('th', '|z|'), el('th', 'observer'), el('th', '|z|'))),
          el('tbody', Array.from({ length: Math.max(groups[0].poles.length, groups[1].poles.length) }, (_, i) => {
            const a = groups[0].poles[i], b = groups[1].poles[i];
            return el('tr', el('td.mono', a ? fmtCplx(a, 6) : ''), el('td.num', a ? Math.hypot(a.re, a.im).toFixed(6) : ''),
              el('td.mono', b ? fmtCplx(b, 6) : ''), el('td.num', b ? Math.hypot(b.re, b.im).toFixed(6) : ''));
          })))))));
}

/** Parses one pole per line: "0.98806", "0.95+0.01j", "0.95 - 0.01i". */
export function parsePoles(text) {
  const out = [];
  text.split(/[\n;,]+/).map(s => s.trim()).filter(Boolean).forEach((s, i) => {
    const m = s.replace(/\s+/g, '').match(/^([+-]?[\d.]+(?:e[+-]?\d+)?)(?:([+-])([\d.]+(?:e[+-]?\d+)?)[ij])?$/i);
    if (!m) throw new Error(`pole ${i + 1}: cannot read "${s}" (write 0.98 or 0.98+0.01j)`);
    out.push({ re: Number(m[1]), im: m[3] ? (m[2] === '-' ? -1 : 1) * Number(m[3]) : 0 });
  });
  return out;
}

function numberField(label, id, { unit, placeholder, value, field } = {}) {
  const input = el('input', { type: 'number', step: 'any', id, placeholder, value, dataset: field ? { field } : undefined });
  return { input, node: el('label', `${label} `, input, unit ? ` ${unit}` : '') };
}

/** Runs a POST that the server handles as a job, showing progress from the stream's job messages. */
export async function runJob(bar, kind, fn, route) {
  bar.set(0.02, `${kind}: submitted…`);
  const off = stream.on('job', (j) => {
    // The server names a job by its request ("POST /api/designs").
    if (route && j.kind && !String(j.kind).includes(route)) return;
    bar.set(j.progress ?? 0, `${j.kind || kind} job #${j.id}: ${j.status}${j.progress != null ? ` ${(j.progress * 100).toFixed(0)} %` : ''}`);
  });
  const t0 = performance.now();
  try {
    const r = await fn();
    bar.set(1, `${kind}: done in ${((performance.now() - t0) / 1000).toFixed(2)} s`);
    return r;
  } catch (e) { bar.set(0, `${kind}: failed`); throw e; }
  finally { off(); }
}

function poleText(p) { return Math.abs(p.im) < 1e-12 ? p.re.toPrecision(8) : `${p.re.toPrecision(8)}${p.im < 0 ? '-' : '+'}${Math.abs(p.im).toPrecision(6)}j`; }

export async function mount(main) {
  const model = await get('/api/model');
  const result = el('div#design-result');
  const bar = progressBar();

  // LQR
  const mn = numberField('m_n', 'lqr-mn', { unit: 'µm', placeholder: 'default 0.083·C_min', field: 'm_n' });
  const umax = numberField('u_max', 'lqr-umax', { unit: 'A', placeholder: 'default 2', field: 'u_max_a' });
  const wi = numberField('integral weight', 'lqr-wi', { placeholder: 'server default', field: 'integral_weight' });
  const of1 = numberField('observer ×', 'lqr-of', { placeholder: 'empty = Kalman (default)', field: 'observer_factor' });
  const lqrBtn = opButton('Design LQR', async () => {
    const body = { method: 'lqr' };
    // µm → m by division: 25 / 1e6 is the double nearest 25e-6, while 25 * 1e-6 is one ulp below it.
    if (mn.input.value !== '') body.m_n = Number(mn.input.value) / 1e6;
    if (umax.input.value !== '') body.u_max_a = Number(umax.input.value);
    if (wi.input.value !== '') body.integral_weight = Number(wi.input.value);
    if (of1.input.value !== '') body.observer_factor = Number(of1.input.value);
    const g = await runJob(bar, 'design', () => post('/api/designs', body), '/api/designs');
    clear(result, gainsetView(g, { title: `Stored gain set #${g.id} (LQR)`, openLoop: model.open_loop_poles_discrete }), nextStep(g));
  }, { cls: 'primary' });
  lqrBtn.querySelector('button').id = 'btn-design-lqr';
  const lqrFields = el('div.row', mn.node, umax.node, wi.node, of1.node);
  guardInputs(lqrFields, [mn.input, umax.input, wi.input, of1.input]);

  // Pole placement
  const poles = el('textarea', { id: 'pp-poles', dataset: { field: 'poles' }, rows: 6, cols: 34, placeholder: 'one pole per line: 0.98806 or 0.97+0.01j' });
  const of2 = numberField('observer ×', 'pp-of', { placeholder: 'empty = Kalman (default)', field: 'observer_factor' });
  // The paper's initial choice is the server's default for pole placement (no "poles" field): all
  // 16 augmented poles at z = exp(−√(K_x/m)·T_s). One click designs it; the poles it used fill the list.
  const initBtn = opButton("Paper's initial choice", async () => {
    const body = { method: 'pole_placement' };
    if (of2.input.value !== '') body.observer_factor = Number(of2.input.value);
    const g = await runJob(bar, 'design', () => post('/api/designs', body), '/api/designs');
    if (g.inputs && Array.isArray(g.inputs.poles)) poles.value = g.inputs.poles.map(p => poleText(cplx(p))).join('\n');
    clear(result, gainsetView(g, { title: `Stored gain set #${g.id} (pole placement, paper's initial choice)`, openLoop: model.open_loop_poles_discrete }), nextStep(g));
  }, { title: 'pole placement with the server default: the 16-fold pole z = exp(−√(K_x/m)·T_s) of the paper, section 6' });
  initBtn.querySelector('button').id = 'btn-paper-poles';
  const ppBtn = opButton('Design by pole placement', async () => {
    const body = { method: 'pole_placement', poles: parsePoles(poles.value) };
    if (!body.poles.length) throw new Error('poles: enter at least one pole');
    if (of2.input.value !== '') body.observer_factor = Number(of2.input.value);
    const g = await runJob(bar, 'design', () => post('/api/designs', body), '/api/designs');
    clear(result, gainsetView(g, { title: `Stored gain set #${g.id} (pole placement)`, openLoop: model.open_loop_poles_discrete }), nextStep(g));
  }, { cls: 'primary' });
  ppBtn.querySelector('button').id = 'btn-design-pp';
  const ppFields = el('div.row', poles, el('div', of2.node));
  guardInputs(ppFields, [poles, of2.input]);

  main.append(
    el('div.grid2',
      el('div.card', el('h2', 'Step II · LQR (Bryson weights)'),
        el('p.hint', `Q = Cᵀ diag(1/m_n²) C on the outputs, R = diag(1/u_max²) on the inputs; the integral weight acts on the integrator states. Observer poles are placed the given factor faster (step III). Model #${model.id}.`),
        lqrFields, lqrBtn),
      el('div.card', el('h2', 'Step II · Pole placement'),
        el('p.hint', 'A closed-loop pole set in the z-plane; the observer is placed the given factor faster (step III).'),
        ppFields, el('div.row', ppBtn, initBtn))),
    el('div.card', bar.node),
    result);
}

function nextStep(g) {
  return el('div.notice', `Gain set #${g.id} stored. `, el('a', { href: `#/step/4?gainset=${g.id}` }, 'Simulate its lift-up (step IV) →'),
    ' · ', el('a', { href: `#/gainsets/${g.id}` }, 'open in gain sets'));
}
