// Identification widgets shared by the step VI, retune and rotation screens: the list of stored
// identification runs and the ISO 14839 zone views (a zone cell, the ISO 14839-3 sensitivity and
// ISO 14839-2 orbit tables with the limits and source the server states).
import { get, qs } from './api.js';
import { el, fmt } from './ui.js';

/** Stored identification runs, newest first. */
export async function identificationRuns() {
  const r = await get('/api/runs' + qs({ kind: 'identification', page_size: 100 }));
  return r.runs || [];
}

/** Zone cell coloured by zone letter. */
export function zoneCell(z) { return el('span.zone', { dataset: { zone: z || '' } }, z || '—'); }

/** ISO 14839-3 (sensitivity peaks per axis) and 14839-2 (orbit) tables, with limits and source. */
export function isoViews(iso3, iso2) {
  const lim = (l, f) => (l ? `A/B ${f(l.ab)} · B/C ${f(l.bc)} · C/D ${f(l.cd)}` : '—');
  const s3 = iso3 ? el('div#iso3',
    el('h3', 'ISO 14839-3: sensitivity peak per axis'),
    el('p.hint', iso3.quantity || ''),
    el('table#iso3-table', el('thead', el('tr', el('th', 'axis'), el('th.num', 'peak'), el('th.num', 'peak (dB)'), el('th.num', 'at (Hz)'), el('th', 'zone'))),
      el('tbody', (iso3.axes || []).map(a => el('tr', { dataset: { axis: a.axis } }, el('td', a.axis), el('td.num', fmt.g(a.peak, 4)),
        el('td.num', Number.isFinite(a.peak) ? (20 * Math.log10(a.peak)).toFixed(1) : '—'), el('td.num', fmt.g(a.peak_hz, 4)), el('td', zoneCell(a.zone)))),
      el('tr', el('th', 'worst'), el('td.num', fmt.g(iso3.worst_peak, 4)), el('td'), el('td'), el('td#iso3-zone', zoneCell(iso3.zone))))),
    el('p.hint', `zone limits (peak |S|): ${lim(iso3.limits, v => fmt.g(v, 3))}. Source: ${iso3.source || '—'}`))
    : el('p.hint', 'ISO 14839-3: not evaluated (needs the finished estimate).');
  const s2 = iso2 ? el('div#iso2',
    el('h3', 'ISO 14839-2: orbit during the run'),
    el('p.hint', iso2.quantity || ''),
    el('table#iso2-table', el('thead', el('tr', el('th', 'end'), el('th.num', 'peak (µm)'), el('th', 'zone'))),
      el('tbody', (iso2.ends || []).map(e => el('tr', el('td', e.end), el('td.num', fmt.um(e.peak_m, 2)), el('td', zoneCell(e.zone)))),
        el('tr', el('th', 'overall'), el('td'), el('td#iso2-zone', zoneCell(iso2.zone))))),
    el('p.hint', `zone limits (0-peak): ${lim(iso2.limits, v => `${fmt.um(v, 0)} µm`)}. Source: ${iso2.source || '—'}`))
    : el('p.hint', 'ISO 14839-2: not evaluated yet.');
  return el('div', s3, s2);
}
