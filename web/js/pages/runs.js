// Runs: list with kind/status filters and cursor paging; each row opens the stored run and says
// what it keeps of its samples (full rate, decimated, evicted into its summary, none) and whether it
// is pinned. A `storage` event (eviction, pin) reloads the pages shown.
import { get, qs } from '../api.js';
import { el, clear, fmt, showProblem } from '../ui.js';
import { samplesState } from '../storage.js';
import { stream } from '../stream.js';

const KINDS = ['', 'liftup_sim', 'liftup', 'land', 'identification', 'rotation', 'touchdown', 'trip', 'recording', 'retune'];
const STATUSES = ['', 'running', 'completed', 'failed', 'aborted'];

export async function mount(main) {
  const kind = el('select#runs-kind', KINDS.map(k => el('option', { value: k }, k || 'any kind')));
  const status = el('select#runs-status', STATUSES.map(s => el('option', { value: s }, s || 'any status')));
  const table = el('tbody');
  const more = el('div.row');
  let rows = [];
  let asked = 0;   // the newest request for the list from its start: an older answer is dropped
  async function load(token = '') {
    const n = token ? asked : ++asked;
    const r = await get('/api/runs' + qs({ kind: kind.value, status: status.value, page_size: 50, page_token: token }));
    if (n !== asked) return;
    render(r, !!token);
  }
  function render(r, append) {
    rows = append ? rows.concat(r.runs || []) : (r.runs || []);
    clear(table, rows.map(run => el('tr.click', { dataset: { id: String(run.id) }, onclick: () => { location.hash = `#/runs/${run.id}`; } },
      el('td.num', `#${run.id}`), el('td', run.kind), el('td', run.status === 'completed' ? el('span.pass', run.status) : run.status === 'running' ? run.status : el('span.fail', run.status)),
      el('td', fmt.time(run.started)), el('td', fmt.time(run.ended)), el('td.num', run.gainset_id != null ? `#${run.gainset_id}` : '—'),
      el('td', run.passed === true ? el('span.pass', 'PASS') : run.passed === false ? el('span.fail', 'FAIL') : '—'),
      samplesCell(run), el('td.pin', run.pinned ? el('span.pinned', { title: 'pinned: its samples are never evicted' }, 'pinned') : ''))));
    clear(more, r.next_page_token ? el('button', { type: 'button', onclick: () => load(r.next_page_token).catch(showProblem) }, 'Load more') : el('span.hint', `${rows.length} runs`));
  }
  // Reload what is shown (every page loaded so far) after a storage change; answers to an older
  // reload are dropped, so the list never goes back to a state before the change.
  async function reload() {
    const n = ++asked;
    const pages = Math.max(1, Math.ceil(rows.length / 50));
    const r = await get('/api/runs' + qs({ kind: kind.value, status: status.value, page_size: Math.min(1000, 50 * pages) }));
    if (n !== asked) return;
    rows = [];
    render(r, false);
  }
  const off = stream.on('event', (e) => { if (e && e.kind === 'storage') reload().catch(showProblem); });
  kind.addEventListener('change', () => load().catch(showProblem));
  status.addEventListener('change', () => load().catch(showProblem));
  main.append(el('div.card', el('h2', 'Runs'), el('div.row', el('label', 'kind ', kind), el('label', 'status ', status)),
    el('div.scroll', el('table#runs-table', el('thead', el('tr', el('th.num', 'id'), el('th', 'kind'), el('th', 'status'), el('th', 'started'), el('th', 'ended'), el('th.num', 'gain set'), el('th', 'metrics'), el('th', 'samples'), el('th', 'pin'))), table)),
    more));
  await load();
  return off;
}

function samplesCell(run) {
  const s = samplesState(run);
  return el('td.samples' + (s.state === 'evicted' || s.state === 'deleted' ? '.evicted' : ''), { dataset: { samples: s.state } }, s.text);
}
