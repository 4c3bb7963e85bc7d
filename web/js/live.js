// The live view shared by the dashboard and step V: one stream subscription feeding a rolling buffer,
// orbit plots per end (last 0.1 s) and rolling traces of positions and dq currents.
import { el } from './ui.js';
import { stream } from './stream.js';
import { RollingBuffer, orbitPlot } from './plots.js';
import { stripChart } from './strip_chart.js';
import { RedrawRate, FRAME_MS } from './redraw_rate.js';

export const POSITION_CHANNELS = ['x_d_m', 'y_d_m', 'x_nd_m', 'y_nd_m'];
export const CURRENT_CHANNELS = ['i_meas_d_d_a', 'i_meas_q_d_a', 'i_meas_d_nd_a', 'i_meas_q_nd_a'];
const LIVE_RATE_HZ = 2000;       // dashboard rate: 20 kHz / 10
const BUFFER_S = 10;             // longest window on screen
const ORBIT_S = 0.1;             // orbit trail length
const LABEL_MS = 100;            // readouts under the orbits: 10 updates/s

/** Radii (µm) of the backup-clearance circle and the ISO 14839-2 zone rings for clearance C_min. */
export function orbitRings(cmin_m) {
  const c = cmin_m * 1e6;
  return [
    { radius_um: 0.3 * c, label: 'A/B', color: '#3fb950', dash: [3, 3] },
    { radius_um: 0.4 * c, label: 'B/C', color: '#d29922', dash: [3, 3] },
    { radius_um: 0.5 * c, label: 'C/D', color: '#f85149', dash: [3, 3] },
    { radius_um: c, label: 'backup clearance', color: '#e6edf3', width: 1.5 },
  ];
}

/** Finds the backup clearance in the model parameters (any key ending in clearance_m). */
export function backupClearance(model) {
  const v = model && model.parameters && model.parameters.backup_clearance_m;
  const value = v && typeof v === 'object' ? v.value : v;
  return Number.isFinite(value) && value > 0 ? { value, key: `model #${model.id} backup_clearance_m` } : null;
}

export function ringSourceNote(clearance) {
  return el('p.hint', `Backup clearance C_min = ${(clearance.value * 1e6).toFixed(0)} µm (${clearance.key}). `,
    'Zone rings A/B 0.3·C_min, B/C 0.4·C_min, C/D 0.5·C_min after ISO 14839-2:2004 as summarised in the project notes ',
    '(notes/control-and-identification.md §3), not checked against the purchased standard.');
}

/**
 * The live view. A stream message only writes into the typed-array ring (RollingBuffer.push) and asks
 * for an animation frame; all drawing happens in that frame, at the rate RedrawRate allows, and only
 * for what changed: the orbits when a new sample arrived, the strip charts by the columns completed
 * since the last redraw.
 */
export function liveView({ clearance }) {
  const names = [...POSITION_CHANNELS, ...CURRENT_CHANNELS];
  const buffer = new RollingBuffer(names, LIVE_RATE_HZ * BUFFER_S);
  const limit_um = clearance.value * 1e6 * 1.15;
  const rings = orbitRings(clearance.value);
  const orbitD = orbitPlot({ title: 'D-end orbit (sensor)', limit_um, rings });
  const orbitND = orbitPlot({ title: 'ND-end orbit (sensor)', limit_um, rings });
  orbitD.canvas.id = 'orbit-d'; orbitND.canvas.id = 'orbit-nd';
  const rate = new RedrawRate();
  let raf = 0, timer = 0, asked = 0, blocks = 0;
  // Counts for tests and benchmarks, kept off the DOM (an attribute written per frame costs a style pass).
  const stats = { frames: 0, redraws: 0, late: 0 };
  const ask = () => { timer = 0; asked = performance.now(); raf = requestAnimationFrame(frame); };
  const schedule = () => {
    if (raf || timer) return;
    const wait = rate.wait(performance.now());
    if (wait > 0) timer = setTimeout(ask, wait); else ask();
  };
  const posPlot = stripChart({ title: 'Positions at the sensors', unit: 'µm', buffer, requestRedraw: schedule,
    channels: POSITION_CHANNELS.map(n => ({ name: n, label: n.replace(/_m$/, '').replace('_', ' '), scale: 1e6, digits: 1 })) });
  const curPlot = stripChart({ title: 'Levitation currents (dq, measured)', unit: 'A', buffer, requestRedraw: schedule,
    channels: CURRENT_CHANNELS.map(n => ({ name: n, label: n.replace('i_meas_', 'i ').replace(/_a$/, ''), scale: 1, digits: 3 })) });
  const info = el('span.hint', 'waiting for telemetry…');
  const off = stream.on('telemetry', (b) => { buffer.push(b); blocks++; schedule(); });
  stream.subscribe(names, LIVE_RATE_HZ);   // re-sent by the stream after every (re)connect

  const orbitN = Math.ceil(ORBIT_S * LIVE_RATE_HZ) + 1;
  const xs = POSITION_CHANNELS.map(() => new Float32Array(orbitN));
  let drawnEnd = NaN, orbitDirty = true, lastLabel = -Infinity;
  function drawOrbits(now) {
    const tEnd = buffer.latestTime();
    if (tEnd === drawnEnd && !orbitDirty) return false;   // nothing new since the last redraw
    drawnEnd = tEnd; orbitDirty = false;
    let n = orbitN;
    POSITION_CHANNELS.forEach((name, c) => { n = Math.min(n, buffer.copyRecent(name, tEnd - ORBIT_S, xs[c], 1e6)); });
    const label = now - lastLabel >= LABEL_MS;
    if (label) lastLabel = now;
    orbitD.draw(xs[0], xs[1], n, { label });
    orbitND.draw(xs[2], xs[3], n, { label });
    if (label) {
      info.textContent = `t = ${tEnd.toFixed(3)} s · ${blocks} blocks · ${stream.subscribed ? stream.subscribed.rate_hz + ' Hz' : ''} · frame gaps ${stream.gaps} · redraws ≤ ${rate.maxRedrawsPerSecond.toFixed(0)}/s`;
    }
    return true;
  }
  function frame() {
    raf = 0;
    const t0 = performance.now();
    stats.frames++;
    if (t0 - asked > 1.5 * FRAME_MS) stats.late++;
    if (!buffer.size) return;
    rate.frame(t0, asked);
    const drew = [drawOrbits(t0), posPlot.draw(t0), curPlot.draw(t0)].some(Boolean);
    if (!drew) return;
    stats.redraws++;
    rate.drew(performance.now() - t0);
  }
  // A hidden tab gets no animation frames (the one asked for waits); shown again, everything is
  // repainted from the ring.
  const onVisibility = () => {
    if (document.hidden) return;
    rate.resume(); orbitDirty = true; posPlot.invalidate(); curPlot.invalidate(); schedule();
  };
  document.addEventListener('visibilitychange', onVisibility);

  const c_um = clearance.value * 1e6;
  const scaleSel = el('select#orbit-scale', { onchange: () => { const l = Number(scaleSel.value); orbitD.setLimit(l); orbitND.setLimit(l); orbitDirty = true; schedule(); } },
    [[limit_um, `±${limit_um.toFixed(0)} µm (backup clearance)`], [0.55 * c_um, `±${(0.55 * c_um).toFixed(0)} µm (zones)`],
      [c_um / 6, `±${(c_um / 6).toFixed(0)} µm`], [c_um / 30, `±${(c_um / 30).toFixed(0)} µm`]]
      .map(([v, label]) => el('option', { value: String(v) }, label)));
  const node = el('div.live',
    el('div.card', el('h2', 'Orbits', info), el('div.row', el('label', 'scale ', scaleSel)), el('div.orbits', orbitD.node, orbitND.node), ringSourceNote(clearance)),
    el('div.card', el('h2', 'Time traces'), posPlot.node, curPlot.node));
  node.liveStats = stats;
  return {
    node, rate,
    destroy() {
      cancelAnimationFrame(raf); clearTimeout(timer); off(); stream.unsubscribe();
      document.removeEventListener('visibilitychange', onVisibility);
      posPlot.destroy(); curPlot.destroy();
    },
  };
}
