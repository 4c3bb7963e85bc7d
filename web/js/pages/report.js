// Commissioning report: choose the gain set and the run of each kind (default: the active gain set
// and the latest runs), then show the server's self-contained HTML report here, print it, or open
// it in a tab of its own. The report is the server's (GET /api/reports/commissioning); this page
// only selects and displays it.
import { get, request, qs } from '../api.js';
import { el, clear, showProblem } from '../ui.js';

const KINDS = [['liftup_sim', 'simulated lift-up'], ['liftup', 'rig lift-up'], ['identification', 'identification'], ['rotation', 'rotation']];

function runOption(run) {
  return el('option', { value: String(run.id) }, `#${run.id} ${run.status} ${run.started}`);
}

export async function mount(main) {
  const gainsets = (await get('/api/gainsets' + qs({ page_size: 100 }))).gainsets || [];
  const gsSel = el('select#report-gainset', { dataset: { field: 'gainset_id' } },
    el('option', { value: '' }, 'the active gain set'),
    gainsets.map(g => el('option', { value: String(g.id) }, `#${g.id} ${g.name} v${g.version} (${g.method})`)));
  const runSels = [];
  for (const [kind, label] of KINDS) {
    const runs = (await get('/api/runs' + qs({ kind, page_size: 50 }))).runs || [];
    const sel = el(`select#report-run-${kind}`, { dataset: { field: 'runs' } },
      el('option', { value: '' }, runs.length ? 'the latest' : 'none stored (the report says missing)'), runs.map(runOption));
    runSels.push([label, sel]);
  }
  const frame = el('iframe#report-frame', { title: 'Commissioning report', sandbox: 'allow-same-origin allow-modals' });
  frame.style.cssText = 'width:100%;height:75vh;border:1px solid #999;background:#fff';
  let html = '';
  function query(format) {
    const runs = runSels.map(([, s]) => s.value).filter(Boolean).join(',');
    return '/api/reports/commissioning' + qs({ format, gainset_id: gsSel.value, runs });
  }
  async function load() {
    html = await request('GET', query('html'));
    frame.srcdoc = html;
  }
  const show = el('button#btn-report-show', { type: 'button', onclick: () => load().catch(showProblem) }, 'Show report');
  const print = el('button#btn-report-print', {
    type: 'button',
    onclick: () => (html ? Promise.resolve() : load()).then(() => frame.contentWindow.print()).catch(showProblem),
  }, 'Print');
  const open = el('button#btn-report-open', {
    type: 'button',
    onclick: async () => {
      try {
        if (!html) await load();
        window.open(URL.createObjectURL(new Blob([html], { type: 'text/html' })), '_blank');
      } catch (e) { showProblem(e); }
    },
  }, 'Open in a new tab');
  const json = el('button#btn-report-json', {
    type: 'button',
    onclick: async () => {
      try {
        const data = await get(query('json'));
        window.open(URL.createObjectURL(new Blob([JSON.stringify(data, null, 2)], { type: 'application/json' })), '_blank');
      } catch (e) { showProblem(e); }
    },
  }, 'JSON');
  main.append(el('div.card', el('h2', 'Commissioning report'),
    el('p.hint', 'Assembled by the server from stored records only: the current model, the chosen gain set and runs, the campaign\'s events, the software version and the configuration digests. A section without its run says missing.'),
    el('div.row', el('label', 'gain set ', gsSel), runSels.map(([label, sel]) => el('label', `${label} `, sel))),
    el('div.row', show, print, open, json)),
  el('div.card', frame));
  await load();
}
