// Plots of recorded traces (simulation results and stored runs) in the layout of the paper's
// Figs. 9–11: x and y position per end (µm), d and q levitation current per end (A), the orbit of the
// lift-up, and the metrics with pass/fail.
import { el, fmt } from './ui.js';
import { timePlot, orbitPlot } from './plots.js';
import { orbitRings } from './live.js';

/** Picks the current channels present per end: measured dq, else reference dq, else measured αβ
 *  (rotation runs record the levitation currents turned into the stator frame). */
export function currentKeys(keys) {
  const has = (k) => keys.includes(k);
  const pick = (end) => {
    const dq = ['d', 'q'].map(ax => [`i_meas_${ax}_${end}_a`, `i_ref_${ax}_${end}_a`].find(has)).filter(Boolean);
    return dq.length ? dq : ['alpha', 'beta'].map(ax => `i_${ax}_${end}_a`).filter(has);
  };
  return { d: pick('d'), nd: pick('nd') };
}

/** "measured" / "reference" / "αβ" and the axis letter of a current channel name. */
function currentLabel(k) {
  const ab = k.match(/^i_(alpha|beta)_/);
  if (ab) return { kind: 'measured, αβ', axis: ab[1] === 'alpha' ? 'α' : 'β' };
  return { kind: k.startsWith('i_meas') ? 'measured' : 'reference', axis: (k.match(/^i_(?:meas|ref)_([dq])_/) || [])[1] || '?' };
}

/**
 * traces: {t_s: [...], x_d_m: [...], ...} (columns). Returns a node with the four figure panels and
 * the orbits; `clearance_m` sizes the orbit rings.
 */
export function traceFigures(traces, { clearance_m, idPrefix = 'tr', onRange } = {}) {
  let t = traces.t_s || traces.time_s || [];
  const keys = Object.keys(traces);
  let src = traces;
  const col = (k, s = 1) => (src[k] || []).map(v => v === null ? null : v * s);
  const cur = currentKeys(keys);
  // Zooming one panel zooms all four (same time axis); onRange lets the caller fetch that range again
  // at full resolution (server-side decimation to the plot width).
  let syncing = false;
  let updating = true;    // no onRange while the panels are being built or refilled
  let plots = [];
  const onZoom = (min, max, from) => {
    if (syncing || !Number.isFinite(min) || !Number.isFinite(max)) return;
    syncing = true;
    for (const p of plots) if (p.plot !== from) p.plot.setScale('x', { min, max });
    syncing = false;
    if (onRange && !updating) onRange(min, max);
  };
  const posPanel = (end, label) => {
    const p = timePlot({ title: `${label}: rotor position`, unit: 'µm', height: 200, onZoom,
      series: [{ label: `x ${label}`, color: '#4fb3ff', digits: 1 }, { label: `y ${label}`, color: '#ffb14f', digits: 1 }] });
    p.fill = () => [t, col(`x_${end}_m`, 1e6), col(`y_${end}_m`, 1e6)];
    p.setData(p.fill());
    p.node.id = `${idPrefix}-pos-${end}`;
    return p;
  };
  const curPanel = (end, label, ks) => {
    const kind = ks.length ? currentLabel(ks[0]).kind : 'none';
    const p = timePlot({ title: `${label}: ${kind.includes('αβ') ? '' : 'dq '}current (${kind})`, unit: 'A', height: 200, onZoom,
      series: ks.map((k, i) => ({ label: `i_${currentLabel(k).axis} ${label}`, color: i ? '#f778ba' : '#7ee787', digits: 3 })) });
    p.fill = () => [t, ...ks.map(k => col(k))];
    p.setData(p.fill());
    p.node.id = `${idPrefix}-cur-${end}`;
    return p;
  };
  plots = [posPanel('d', 'D-end'), posPanel('nd', 'ND-end'), curPanel('d', 'D-end', cur.d), curPanel('nd', 'ND-end', cur.nd)];
  updating = false;
  const node = el('div.figs', ...plots.map(p => el('div.card', p.node)));
  let orbits = null;
  if (clearance_m) {
    const lim = clearance_m * 1e6 * 1.15;
    const oD = orbitPlot({ title: 'D-end orbit', limit_um: lim, rings: orbitRings(clearance_m) });
    const oND = orbitPlot({ title: 'ND-end orbit', limit_um: lim, rings: orbitRings(clearance_m) });
    oD.draw(col('x_d_m', 1e6), col('y_d_m', 1e6));
    oND.draw(col('x_nd_m', 1e6), col('y_nd_m', 1e6));
    orbits = el('div.card', el('h2', 'Orbits over the run'), el('div.row', oD.node, oND.node));
  }
  /** Replaces the data (e.g. a zoomed range re-read at full resolution), keeping the current zoom. */
  function update(next) {
    src = next; t = next.t_s || next.time_s || [];
    updating = true;
    for (const p of plots) p.setData(p.fill(), false);
    updating = false;
  }
  return { node: el('div', node, orbits), update, destroy: () => plots.forEach(p => p.destroy()) };
}

function metricValue(k, v) {
  if (typeof v !== 'number') return String(v);
  if (/_m$/.test(k)) return `${fmt.um(v, 2)} µm`;
  if (/_a$/.test(k)) return `${v.toFixed(3)} A`;
  if (/_s$/.test(k)) return `${fmt.ms(v, 2)} ms`;
  if (/_db$/.test(k)) return `${v.toFixed(1)} dB`;
  if (/_rpm$/.test(k)) return `${v.toFixed(0)} r/min`;
  return fmt.g(v, 5);
}

/** "D" / "ND" for a path segment naming a bearing end, else null. */
function endLabel(seg) {
  if (/^(nd|non_drive(_end)?|ND)$/i.test(seg)) return 'ND';
  if (/^(d|drive(_end)?|D)$/i.test(seg)) return 'D';
  return null;
}

/**
 * Rows of `metrics.requirements` (docs/api.md): {"<metric>": {limit, unit, comparison, source, note,
 * ends: [{end, value, pass}], pass}, "levitation": {limit: "text", value, pass, source}, ...} → one row
 * per metric and end, with the server's limit, comparison, verdict and the limit's source.
 */
export function requirementRows(req) {
  const rows = [];
  for (const [name, r] of Object.entries(req || {})) {
    if (!r || typeof r !== 'object') continue;
    const common = { leaf: name, limit: r.limit, comparison: r.comparison, source: r.source, note: r.note, fromRequirements: true };
    if (Array.isArray(r.ends)) for (const e of r.ends) rows.push({ ...common, path: [e.end, name], value: e.value, passed: e.pass });
    else rows.push({ ...common, path: [name], value: r.value, passed: r.pass });
  }
  return rows;
}

/**
 * Metrics with pass/fail as the server reports them. Accepts flat {name: number}, rows
 * {name: {value, limit, passed}}, or nested per end ({drive_end: {overshoot_m, ...}, ...}). When the
 * server sends `requirements` (limit, verdict and source per metric and end) those rows come first and
 * carry the verdict; the remaining figures are listed without a limit. Without requirements a row
 * fails when the server's `failures` list names it. The UI never re-judges a value.
 */
export function metricsTable(metrics, passed) {
  let M = metrics || {};
  // A rig run nests the judged block ({"liftup": {ends, pass, failures, requirements}, "samples", ...}):
  // judge from that block, and keep the run's other figures as rows.
  if (!M.requirements && !Array.isArray(M)) {
    const k = Object.keys(M).find(key => M[key] && typeof M[key] === 'object' && M[key].requirements);
    if (k) { const { [k]: block, ...others } = M; M = { ...others, ...block }; }
  }
  const overall = passed ?? M.passed ?? M.pass;
  const failures = Array.isArray(M.failures) ? M.failures.map(String) : [];
  const reqRows = requirementRows(M.requirements);
  const covered = new Set(reqRows.map(r => r.path.join('|')));
  const rows = [];
  const walk = (o, path) => {
    for (const [k, v] of Object.entries(o)) {
      if (k === 'requirements' || (!path.length && ['pass', 'passed', 'failures'].includes(k))) continue;
      // Per-end arrays ({"ends": [D, ND]}) become D / ND rows.
      if (Array.isArray(v) && v.every(e => e && typeof e === 'object')) {
        v.forEach((e, i) => walk(e, [...path, v.length === 2 ? ['D', 'ND'][i] : `${k}[${i}]`]));
      } else if (v && typeof v === 'object' && !Array.isArray(v) && !('value' in v)) walk(v, [...path, k]);
      else if (v && typeof v === 'object' && 'value' in v) rows.push({ path: [...path, k], leaf: k, ...v });
      else if (typeof v === 'number' || typeof v === 'boolean' || typeof v === 'string') rows.push({ path: [...path, k], leaf: k, value: v });
    }
  };
  if (Array.isArray(M)) M.forEach(m => rows.push({ path: [m.name], leaf: m.name, ...m })); else walk(M, []);
  const passCell = (p) => p === true ? el('span.pass', 'PASS') : p === false ? el('span.fail', 'FAIL') : el('span.hint', '—');
  const rest = rows.filter((m) => {
    const end = m.path.map(endLabel).find(Boolean);
    return !covered.has([end, m.leaf].filter(Boolean).join('|'));
  });
  const limitText = (m) => {
    if (m.limit === undefined || m.limit === null) return '—';
    const v = typeof m.limit === 'number' ? metricValue(m.leaf, m.limit) : String(m.limit);
    return m.comparison && typeof m.limit === 'number' ? `${m.comparison.replace('<=', '≤').replace('>=', '≥')} ${v}` : v;
  };
  return el('div',
    overall !== undefined ? el('p', 'Overall: ', el('span#metrics-overall', passCell(overall))) : null,
    failures.length ? el('ul.fail-list', failures.map(f => el('li.fail', f))) : null,
    el('table#metrics', el('thead', el('tr', el('th', 'metric'), el('th.num', 'value'), el('th.num', 'limit'), el('th', 'result'), el('th', 'limit source'))),
      el('tbody',
        reqRows.map(m => el('tr', { dataset: { metric: m.path.join('.'), requirement: 'yes' }, title: m.note || '' },
          el('td.mono', m.path.join(' · ')), el('td.num', metricValue(m.leaf, m.value)), el('td.num', limitText(m)), el('td', passCell(m.passed)),
          el('td.hint', m.source || '—'))),
        rest.map((m) => {
          const end = m.path.map(endLabel).find(Boolean);
          const named = failures.some(f => f.includes(m.leaf) && (!end || f.startsWith(end + ' ')));
          // Without requirements, per-end figures are judged by the server (its failures list names each failed one).
          const judged = !reqRows.length && (m.limit !== undefined || !!end);
          const p = m.passed ?? m.pass ?? (named ? false : judged && typeof overall === 'boolean' ? true : undefined);
          return el('tr', { dataset: { metric: m.path.join('.') } }, el('td.mono', m.path.join(' · ')), el('td.num', metricValue(m.leaf, m.value)),
            el('td.num', limitText(m)), el('td', passCell(p)), el('td.hint', ''));
        }))));
}
