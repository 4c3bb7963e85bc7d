// Runs: list with kind/status filters and cursor paging; each row opens the stored run.
import { get, qs } from '../api.js';
import { el, clear, fmt, showProblem } from '../ui.js';

const KINDS = ['', 'liftup_sim', 'liftup', 'land', 'identification', 'rotation', 'touchdown', 'trip', 'recording', 'retune'];
const STATUSES = ['', 'running', 'completed', 'failed', 'aborted'];

export async function mount(main) {
  const kind = el('select#runs-kind', KINDS.map(k => el('option', { value: k }, k || 'any kind')));
  const status = el('select#runs-status', STATUSES.map(s => el('option', { value: s }, s || 'any status')));
  const table = el('tbody');
  const more = el('div.row');
  let rows = [];
  async function load(token = '') {
    const r = await get('/api/runs' + qs({ kind: kind.value, status: status.value, page_size: 50, page_token: token }));
    rows = token ? rows.concat(r.runs || []) : (r.runs || []);
    clear(table, rows.map(run => el('tr.click', { dataset: { id: String(run.id) }, onclick: () => { location.hash = `#/runs/${run.id}`; } },
      el('td.num', `#${run.id}`), el('td', run.kind), el('td', run.status === 'completed' ? el('span.pass', run.status) : run.status === 'running' ? run.status : el('span.fail', run.status)),
      el('td', fmt.time(run.started)), el('td', fmt.time(run.ended)), el('td.num', run.gainset_id != null ? `#${run.gainset_id}` : '—'),
      el('td', run.passed === true ? el('span.pass', 'PASS') : run.passed === false ? el('span.fail', 'FAIL') : '—'))));
    clear(more, r.next_page_token ? el('button', { type: 'button', onclick: () => load(r.next_page_token).catch(showProblem) }, 'Load more') : el('span.hint', `${rows.length} runs`));
  }
  kind.addEventListener('change', () => load().catch(showProblem));
  status.addEventListener('change', () => load().catch(showProblem));
  main.append(el('div.card', el('h2', 'Runs'), el('div.row', el('label', 'kind ', kind), el('label', 'status ', status)),
    el('div.scroll', el('table#runs-table', el('thead', el('tr', el('th.num', 'id'), el('th', 'kind'), el('th', 'status'), el('th', 'started'), el('th', 'ended'), el('th.num', 'gain set'), el('th', 'metrics'))), table)),
    more));
  await load();
}
