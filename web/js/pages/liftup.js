// Step V: lift-up on the rig, live: gain set selection (activate), lift-up / land, rotation tests,
// live orbits and traces, and the latest lift-up run's metrics once stored.
import { get, post, qs } from '../api.js';
import { el, opButton, showProblem, clear } from '../ui.js';
import { session, refreshRig } from '../session.js';
import { liveView } from '../live.js';
import { metricsTable } from '../traces.js';
import { rigControls, rigCard, gainsetPicker, clearanceFromModel, activationBlocked } from './common.js';
import { rotationPanel } from './rotation.js';

export async function mount(main) {
  const clearance = await clearanceFromModel();
  const { sel } = await gainsetPicker({ id: 'liftup-gainset' });
  const activate = opButton('Activate', async () => {
    await post(`/api/gainsets/${Number(sel.value)}/activate`, {});
    await refreshRig();
  }, { extra: () => activationBlocked(sel.value ? Number(sel.value) : null) });
  activate.querySelector('button').id = 'btn-activate-liftup';
  sel.addEventListener('change', () => session.changed());
  // Rotation (after the lift-up, as in the paper's section 5.2 at 150 and 300 r/min).
  const rotation = rotationPanel({ clearance });
  const rig = rigCard();
  const live = liveView({ clearance });
  const lastRun = el('div#liftup-last-run', el('span.hint', 'loading…'));
  async function loadLast() {
    try {
      const r = await get('/api/runs' + qs({ kind: 'liftup', page_size: 1 }));
      const run = (r.runs || [])[0];
      if (!run) { clear(lastRun, el('span.hint', 'no lift-up run stored yet')); return; }
      const full = await get(`/api/runs/${run.id}`);
      clear(lastRun, el('p', el('a', { href: `#/runs/${full.id}` }, `run #${full.id}`), ` · ${full.status} · gain set #${full.gainset_id ?? '—'}`),
        full.metrics && Object.keys(full.metrics).length ? metricsTable(full.metrics, full.passed) : el('span.hint', 'no metrics yet (stored when the lift-up run ends)'));
    } catch (e) { showProblem(e); }
  }
  loadLast();
  let lastState = session.rig && session.rig.state;
  const off = session.onChange(() => {
    const s = session.rig && session.rig.state;
    if (s !== lastState) { lastState = s; loadLast(); }
  });
  main.append(
    el('div.grid3',
      el('div.card', el('h2', 'Step V · Lift-up on the rig'),
        el('p.hint', 'Activate the gain set that passed step IV, then lift up. TRIP (top right) drops the rotor onto the backup bearings at once.'),
        el('div.row', el('label', 'gain set ', sel), activate), rigControls({ gainsetId: () => Number(sel.value) || null }),
        el('h3', 'Rotation (paper section 5.2)'), rotation.node),
      el('div.card', el('h2', 'Rig and loop health'), rig.node),
      el('div.card', el('h2', 'Latest lift-up run'), lastRun)),
    live.node);
  return () => { off(); rig.destroy(); live.destroy(); rotation.destroy(); };
}
