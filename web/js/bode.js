// Bode plot of one FRF element G_ij: magnitude (dB), phase (deg) and coherence γ², three uPlot charts
// on one logarithmic frequency axis with a shared cursor. The charts are created once with a fixed set
// of series slots (measured, model, compared run, its model); every update goes through setData, so a
// live identification that adds a point per message never re-creates a chart.
import uPlot from '../vendor/uPlot.esm.js';
import { el } from './ui.js';

let syncCounter = 0;

/** |z| in dB and arg z in degrees of a complex number given as [re, im] or {re, im}. */
export function dbDeg(z) {
  const re = Array.isArray(z) ? Number(z[0]) : Number(z.re);
  const im = Array.isArray(z) ? Number(z[1]) : Number(z.im);
  return { db: 20 * Math.log10(Math.hypot(re, im)), deg: Math.atan2(im, re) * 180 / Math.PI };
}

/**
 * Unwraps a phase sequence (deg, ordered by frequency) so consecutive points differ by less than
 * 180°: a sampled delay turns the phase through several turns over 1–750 Hz, and a wrapped line
 * would draw vertical jumps. The first point stays in (−180, 180].
 */
export function unwrapDeg(deg) {
  const out = new Array(deg.length);
  let shift = 0;
  for (let k = 0; k < deg.length; k++) {
    if (k > 0 && Number.isFinite(deg[k]) && Number.isFinite(deg[k - 1])) {
      const d = deg[k] + shift - out[k - 1];
      if (d > 180) shift -= 360 * Math.round(d / 360);
      else if (d < -180) shift += 360 * Math.round(-d / 360);
    }
    out[k] = deg[k] + shift;
  }
  return out;
}

/**
 * Curve {f_hz:[], mag_db:[], phase_deg:[], coherence:[]} sorted by frequency (points may arrive in
 * any order), phase unwrapped. Missing arrays stay missing.
 */
export function sortCurve(c) {
  const n = (c.f_hz || []).length;
  const order = [...Array(n).keys()].sort((a, b) => c.f_hz[a] - c.f_hz[b]);
  const pick = (a) => (Array.isArray(a) ? order.map(i => (a[i] === undefined ? null : a[i])) : null);
  const phase = pick(c.phase_deg);
  return { f_hz: order.map(i => c.f_hz[i]), mag_db: pick(c.mag_db), phase_deg: phase ? unwrapDeg(phase) : null, coherence: pick(c.coherence) };
}

/**
 * Each curve is unwrapped on its own, so two curves of the same element may start a turn apart (a
 * phase near ±180° lands on either side). Shift every curve by whole turns so that its first point is
 * within 180° of the first curve with a phase at the nearest frequency.
 */
export function alignPhases(curves) {
  const ref = curves.find(c => c && c.phase_deg && c.phase_deg.some(Number.isFinite));
  if (!ref) return;
  const refAt = (f) => {
    let best = null, dist = Infinity;
    ref.f_hz.forEach((x, k) => { const d = Math.abs(Math.log(x / f)); if (Number.isFinite(ref.phase_deg[k]) && d < dist) { dist = d; best = ref.phase_deg[k]; } });
    return best;
  };
  for (const c of curves) {
    if (!c || c === ref || !c.phase_deg) continue;
    const k = c.phase_deg.findIndex(Number.isFinite);
    if (k < 0) continue;
    const turns = Math.round((refAt(c.f_hz[k]) - c.phase_deg[k]) / 360);
    if (turns) c.phase_deg = c.phase_deg.map(v => (v === null ? null : v + 360 * turns));
  }
}

const AXIS = { stroke: '#9aa8b5', grid: { stroke: '#263039' }, ticks: { stroke: '#33404b' } };

/**
 * slots: [{label, color, points: bool (markers, no line), dash}] — fixed for the chart's life.
 * Returns {node, setCurves(curves), destroy()}; curves[k] fills slot k (null/undefined: empty).
 */
export function bodePlot({ slots, idPrefix = 'bode', height = 190 }) {
  const key = `bode-${++syncCounter}`;
  const series = (withCoherence) => [{ label: 'f (Hz)', value: (u, v) => (v == null ? '—' : v.toPrecision(4)) },
    ...slots.map(s => ({
      label: s.label, stroke: s.color, width: 1, dash: s.dash, spanGaps: true,
      paths: s.points ? () => null : undefined,
      points: s.points ? { show: true, size: 6, fill: s.color, stroke: s.color } : { show: false },
      // Model curves have no coherence: hidden (and out of the legend's toggles) on that chart only.
      show: !(withCoherence && s.noCoherence),
      value: (u, v) => (v == null ? '—' : v.toFixed(withCoherence ? 3 : 1)),
    }))];
  const make = (title, unit, range, withCoherence = false, legend = false) => {
    const host = el('div.plot-wrap');
    const opts = {
      title, width: 600, height,
      scales: { x: { time: false, distr: 3, log: 10 }, y: range ? { range } : {} },
      cursor: { sync: { key }, drag: { x: true, y: false, setScale: true } },
      legend: { show: legend, live: true },   // one legend (on the magnitude chart) serves all three: same slots, shared cursor
      axes: [{ ...AXIS, label: withCoherence ? 'f (Hz)' : undefined }, { ...AXIS, label: unit, size: 60 }],
      series: series(withCoherence),
    };
    const plot = new uPlot(opts, [[], ...slots.map(() => [])], host);
    return { host, plot };
  };
  const mag = make('magnitude', 'dB', null, false, true);
  const phase = make('phase', 'deg');
  const coh = make('coherence γ²', 'γ²', [0, 1.05], true);
  mag.host.id = `${idPrefix}-mag`; phase.host.id = `${idPrefix}-phase`; coh.host.id = `${idPrefix}-coh`;
  const charts = [mag, phase, coh];
  const node = el('div.bode', mag.host, phase.host, coh.host);
  const ro = new ResizeObserver(() => {
    const w = Math.max(320, Math.floor(node.getBoundingClientRect().width || 600));
    for (const c of charts) if (Math.abs(w - c.plot.width) > 2) c.plot.setSize({ width: w, height });
  });
  ro.observe(node);

  /** Joins the slots' curves on the union of their frequencies (uPlot.join, gaps as null). */
  function setCurves(curves) {
    const sorted = slots.map((_, k) => (curves[k] && curves[k].f_hz && curves[k].f_hz.length ? sortCurve(curves[k]) : null));
    alignPhases(sorted);
    const tables = (field) => sorted.map(c => (c && c[field] ? [c.f_hz, c[field]] : [[], []]));
    const fill = (field) => {
      const ts = tables(field);
      const any = ts.some(t => t[0].length);
      return any ? uPlot.join(ts) : [[], ...slots.map(() => [])];
    };
    mag.plot.setData(fill('mag_db'));
    phase.plot.setData(fill('phase_deg'));
    coh.plot.setData(fill('coherence'));
    const measured = sorted[0] ? sorted[0].f_hz.length : 0;
    node.dataset.points = String(measured);
    // Points drawn per slot ("7,7,7,7"): what each trace (e.g. run A and run B) really holds.
    node.dataset.slotPoints = sorted.map(c => (c ? c.f_hz.length : 0)).join(',');
  }
  return { node, setCurves, destroy() { ro.disconnect(); for (const c of charts) c.plot.destroy(); } };
}
