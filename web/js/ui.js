// DOM helpers shared by every page: element builder, problem-detail banner, operator-only controls
// (disabled with the reason shown for viewers), number formatting in the on-screen units.

/** el('div.card#id', {attrs}, ...children) */
export function el(spec, attrs, ...children) {
  // Anything but a plain object in the attrs position is a child (text, number, node, array, null).
  if (attrs === null || attrs === undefined || typeof attrs !== 'object' || attrs instanceof Node || Array.isArray(attrs)) {
    children.unshift(attrs); attrs = {};
  }
  const m = spec.match(/^([a-z0-9]+)?((?:[.#][\w-]+)*)$/i);
  const node = document.createElement(m[1] || 'div');
  for (const part of (m[2] || '').match(/[.#][\w-]+/g) || []) {
    if (part[0] === '.') node.classList.add(part.slice(1)); else node.id = part.slice(1);
  }
  for (const [k, v] of Object.entries(attrs || {})) {
    if (v === undefined || v === null || v === false) continue;
    if (k.startsWith('on')) node.addEventListener(k.slice(2), v);
    else if (k === 'dataset') Object.assign(node.dataset, v);
    else if (k in node && typeof v !== 'string') node[k] = v;
    else node.setAttribute(k, v === true ? '' : v);
  }
  append(node, children);
  return node;
}
function append(node, children) {
  for (const c of children.flat(Infinity)) {
    if (c === null || c === undefined || c === false) continue;
    node.append(c instanceof Node ? c : document.createTextNode(String(c)));
  }
}
export function clear(node, ...children) { node.replaceChildren(); append(node, children); return node; }

// ---- problem details -------------------------------------------------------------------------------
/** A rendered RFC 9457 problem: status, title, detail, and extension members (e.g. reasons[]). */
export function problemView(err, { dismissable = false } = {}) {
  const p = err && err.problem ? err.problem : { title: 'Error', detail: String(err && err.message || err) };
  const known = new Set(['type', 'title', 'status', 'detail', 'instance']);
  const extra = Object.entries(p).filter(([k]) => !known.has(k));
  const box = el('div.problem', { role: 'alert' },
    dismissable ? el('button', { type: 'button', onclick: () => box.remove(), title: 'Dismiss' }, '×') : null,
    el('span.status', p.status ? String(p.status) : ''), el('span.title', p.title || 'Error'),
    p.detail ? el('div.detail', p.detail) : null,
    ...extra.map(([k, v]) => el('div.detail', `${k}: ${typeof v === 'string' ? v : JSON.stringify(v, null, 1)}`)),
    p.instance ? el('div.hint', p.instance) : null);
  return box;
}
/** Shows a problem in the global banner (under the nav), newest first, at most 4; the input the
 *  problem's `field` names (data-field) is outlined until it is edited. */
export function showProblem(err) {
  const field = err && err.problem && err.problem.field;
  if (field) {
    for (const input of document.querySelectorAll(`[data-field="${CSS.escape(field)}"]`)) {
      input.classList.add('bad');
      input.addEventListener('input', () => input.classList.remove('bad'), { once: true });
    }
  }
  const host = document.getElementById('problems');
  host.prepend(problemView(err, { dismissable: true }));
  while (host.children.length > 4) host.lastChild.remove();
}
export function clearProblems() { document.getElementById('problems').replaceChildren(); }

// ---- operator-only controls -------------------------------------------------------------------------
// Every control that changes the rig, the model or the gains is registered here; the session decides
// whether it is enabled and, if not, the reason is written next to it (not only in a tooltip).
const guarded = new Set();
let reasonNow = () => null;
export function setPermission(fn) { reasonNow = fn; refreshGuards(); }
export function refreshGuards() {
  for (const g of [...guarded]) {
    if (!g.node.isConnected && g.mounted) { guarded.delete(g); continue; }
    if (g.node.isConnected) g.mounted = true;
    const reason = reasonNow(g.kind) || (g.extra ? g.extra() : null);
    for (const c of g.controls) c.disabled = !!reason;
    g.why.textContent = reason || '';
    g.node.title = reason || g.title || '';
  }
}
/**
 * An operator-only button (or any control set). kind: 'act' (needs operator), extra(): a further
 * reason to be disabled (e.g. "select a gain set first") or null.
 */
export function opButton(label, onclick, { cls = '', kind = 'act', extra, title } = {}) {
  const b = el('button' + (cls ? '.' + cls.split(' ').join('.') : ''), { type: 'button', title }, label);
  const why = el('span.why');
  const wrap = el('span.op', b, why);
  b.addEventListener('click', async () => {
    if (b.disabled) return;
    b.disabled = true;
    try { await onclick(b); } catch (e) { if (e.name !== 'AbortError') showProblem(e); }
    finally { refreshGuards(); }
  });
  const g = { node: wrap, controls: [b], why, kind, extra, title, mounted: false };
  guarded.add(g);
  queueMicrotask(refreshGuards);
  return wrap;
}
/** Guard arbitrary inputs (e.g. editable model fields) with the same rule. */
export function guardInputs(node, controls, { kind = 'act' } = {}) {
  const why = el('span.why');
  node.append(why);
  guarded.add({ node, controls, why, kind, mounted: false });
  queueMicrotask(refreshGuards);
}

// ---- formatting in on-screen units -------------------------------------------------------------------
export const fmt = {
  um: (m, d = 1) => Number.isFinite(m) ? (m * 1e6).toFixed(d) : '—',
  a: (a, d = 3) => Number.isFinite(a) ? a.toFixed(d) : '—',
  db: (x, d = 1) => Number.isFinite(x) ? x.toFixed(d) : '—',
  rpm: (radps) => Number.isFinite(radps) ? (radps * 60 / (2 * Math.PI)).toFixed(0) : '—',
  g: (x, d = 4) => (x === null || x === undefined || !Number.isFinite(Number(x))) ? '—' : Number(x).toPrecision(d),
  time: (t) => { if (!t) return '—'; const d = new Date(t); return Number.isNaN(d.getTime()) ? String(t) : d.toLocaleString(undefined, { hour12: false }); },
  ms: (s, d = 1) => Number.isFinite(s) ? (s * 1e3).toFixed(d) : '—',
};
/** Complex number from the server's JSON: {re, im} or [re, im] or a real. */
export function cplx(z) {
  if (Array.isArray(z)) return { re: Number(z[0]), im: Number(z[1] ?? 0) };
  if (z && typeof z === 'object') return { re: Number(z.re ?? z.real), im: Number(z.im ?? z.imag ?? 0) };
  return { re: Number(z), im: 0 };
}
export function fmtCplx(z, d = 5) {
  const { re, im } = cplx(z);
  if (Math.abs(im) < 1e-12) return re.toFixed(d);
  return `${re.toFixed(d)} ${im < 0 ? '−' : '+'} ${Math.abs(im).toFixed(d)}j`;
}

/** A matrix (array of rows) as a compact table. */
export function matrixView(rows, { rowLabels, colLabels, digits = 4 } = {}) {
  if (!Array.isArray(rows) || !rows.length) return el('div.hint', 'empty');
  const rr = Array.isArray(rows[0]) ? rows : [rows];
  return el('div.scroll', el('table.matrix',
    colLabels ? el('thead', el('tr', el('th'), colLabels.map(c => el('th.num', c)))) : null,
    el('tbody', rr.map((r, i) => el('tr', rowLabels ? el('th', rowLabels[i] ?? '') : null,
      r.map(v => el('td.num', fmt.g(v, digits))))))));
}

/** A progress bar bound to a job: returns {node, set(fraction, text)}. */
export function progressBar() {
  const bar = el('div');
  const text = el('span.hint', '');
  const node = el('div.row', el('div.progress', bar), text);
  return { node, set(f, t) { bar.style.width = `${Math.round(Math.max(0, Math.min(1, f)) * 100)}%`; text.textContent = t ?? ''; } };
}
