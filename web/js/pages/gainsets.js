// Gain sets: list (newest first, paged), inspect one, compare two, activate (the server's refusal —
// 409 wrong rig state, 422 unstable on the current model — is shown as its problem detail).
import { get, post, qs } from '../api.js';
import { el, opButton, showProblem, clear, fmt, cplx, matrixView, problemView } from '../ui.js';
import { session, refreshRig } from '../session.js';
import { zPlane } from '../plots.js';
import { gainsetView } from './design.js';
import { activationBlocked } from './common.js';

export async function mount(main, params) {
  const listBox = el('div.card');
  const detail = el('div#gainset-detail');
  const compareBox = el('div#gainset-compare');
  main.append(listBox, compareBox, detail);
  const picked = new Set();
  let items = [];
  let next = '';

  async function load(token = '') {
    const r = await get('/api/gainsets' + qs({ page_size: 50, page_token: token }));
    const page = Array.isArray(r) ? r : (r.gainsets || r.items || []);
    items = token ? items.concat(page) : page;
    next = r.next_page_token || '';
    renderList();
  }
  function renderList() {
    const active = session.rig && session.rig.active_gainset_id;
    const cmp = el('button', { type: 'button', id: 'btn-compare', disabled: picked.size !== 2, onclick: () => compare([...picked]) }, 'Compare selected (2)');
    clear(listBox, el('h2', 'Gain sets', el('span.hint', `${items.length} shown`)),
      el('div.scroll', el('table#gainset-list', el('thead', el('tr', el('th', ''), el('th.num', 'id'), el('th', 'method'), el('th.num', 'model'),
        el('th', 'stable'), el('th.num', 'spectral radius'), el('th', 'created'), el('th', ''))),
      el('tbody', items.map(g => {
        const box = el('input', { type: 'checkbox', checked: picked.has(g.id), onchange: () => { box.checked ? picked.add(g.id) : picked.delete(g.id); cmp.disabled = picked.size !== 2; } });
        return el('tr.click', { dataset: { id: String(g.id) }, onclick: (ev) => { if (ev.target !== box) location.hash = `#/gainsets/${g.id}`; } },
          el('td', box), el('td.num', `#${g.id}`), el('td', g.method || '—'), el('td.num', g.model_id ?? '—'),
          el('td', g.stable === false ? el('span.fail', 'no') : g.stable ? el('span.pass', 'yes') : '—'),
          el('td.num', fmt.g(g.spectral_radius ?? (g.verdict || {}).spectral_radius, 6)), el('td', fmt.time(g.created)), el('td', g.id === active || g.active ? el('span.pill.measured', 'active') : ''));
      })))),
      el('div.row', cmp, next ? el('button', { type: 'button', onclick: () => load(next).catch(showProblem) }, 'Load more') : null));
  }

  async function inspect(id) {
    const g = await get(`/api/gainsets/${id}`);
    const refusal = el('div');
    const act = opButton(`Activate #${g.id}`, async () => {
      refusal.replaceChildren();
      try {
        await post(`/api/gainsets/${g.id}/activate`, {});
        await refreshRig();
        await inspect(g.id);
        detail.querySelector('.card').append(el('div.notice', `Gain set #${g.id} is active.`));
        await load();
      }
      catch (e) { refusal.append(el('h3', 'Activation refused by the server'), problemView(e)); }
    }, { cls: 'primary', extra: () => activationBlocked(g.id) });
    act.querySelector('button').id = 'btn-activate';
    clear(detail, el('div.card', el('div.row', el('h2', `Gain set #${g.id}`), act), refusal), gainsetView(g));
  }

  async function compare(ids) {
    const [a, b] = await Promise.all(ids.sort((x, y) => x - y).map(id => get(`/api/gainsets/${id}`)));
    const zp = zPlane({ title: `closed-loop poles: #${a.id} × vs #${b.id} +` });
    zp.draw([
      { label: `#${a.id} closed loop`, poles: (a.closed_loop_poles || []).map(cplx), marker: 'x', color: '#4fb3ff' },
      { label: `#${b.id} closed loop`, poles: (b.closed_loop_poles || []).map(cplx), marker: '+', color: '#f778ba' },
      { label: `#${a.id} observer`, poles: (a.observer_poles || []).map(cplx), marker: 'o', color: '#7ee787' },
      { label: `#${b.id} observer`, poles: (b.observer_poles || []).map(cplx), marker: 'o', color: '#ffb14f' },
    ]);
    const keys = [...new Set([...Object.keys(a.inputs || {}), ...Object.keys(b.inputs || {})])];
    const show = (v) => v === undefined ? '—' : typeof v === 'object' ? `${Array.isArray(v) ? v.length + ' values' : JSON.stringify(v)}` : String(v);
    const maxAbs = (g, m) => Math.max(0, ...((g[m] || []).flat().map(Math.abs)));
    clear(compareBox, el('div.grid2',
      el('div.card', el('h2', `Compare #${a.id} and #${b.id}`),
        el('table#compare-table', el('thead', el('tr', el('th', ''), el('th', `#${a.id}`), el('th', `#${b.id}`))),
          el('tbody',
            el('tr', el('td', 'method'), el('td', a.method), el('td', b.method)),
            el('tr', el('td', 'model'), el('td', `#${a.model_id}`), el('td', `#${b.model_id}`)),
            el('tr', el('td', 'stable'), el('td', String(a.stable)), el('td', String(b.stable))),
            el('tr', el('td', 'spectral radius'), el('td.num', fmt.g((a.verdict || {}).spectral_radius ?? a.spectral_radius, 7)), el('td.num', fmt.g((b.verdict || {}).spectral_radius ?? b.spectral_radius, 7))),
            ...['K', 'K_I', 'L'].map(m => el('tr', el('td', `max |${m}|`), el('td.num', fmt.g(maxAbs(a, m))), el('td.num', fmt.g(maxAbs(b, m))))),
            ...keys.map(k => el('tr', el('td.mono', k), el('td', show((a.inputs || {})[k])), el('td', show((b.inputs || {})[k]))))))),
      el('div.card', zp.node)),
    el('div.grid2', el('div.card', el('h3', `K #${a.id}`), matrixView(a.K)), el('div.card', el('h3', `K #${b.id}`), matrixView(b.K))));
  }

  await load();
  if (params[0]) await inspect(Number(params[0]));
  // The "active" marker follows the rig: re-render the list when the active gain set changes.
  let active = session.rig && session.rig.active_gainset_id;
  return session.onChange(() => {
    const now = session.rig && session.rig.active_gainset_id;
    if (now !== active) { active = now; renderList(); }
  });
}
