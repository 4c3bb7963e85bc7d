// Dashboard: rig state and controls, live orbits and traces, event log, loop health.
import { el } from '../ui.js';
import { liveView } from '../live.js';
import { rigControls, rigCard, eventLog, clearanceFromModel } from './common.js';

export async function mount(main) {
  const clearance = await clearanceFromModel();
  const rig = rigCard();
  const events = eventLog();
  const live = liveView({ clearance });
  main.append(
    el('div.grid3',
      el('div.card', el('h2', 'Rig'), rigControls(), el('p.hint', 'Lift-up uses the active gain set. TRIP (top right) is always available to operators.'), rig.node),
      el('div.card', el('h2', 'Event log'), events.node)),
    live.node);
  return () => { rig.destroy(); events.destroy(); live.destroy(); };
}
