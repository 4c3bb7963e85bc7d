// Reading the identification answers of docs/api.md ("Identification, retune, rotation") into Bode
// curves and progress text. Pure functions (no DOM), checked by tests/browser/test_units.mjs. The UI draws
// what the server computed: magnitudes and phases come from the API's *_magnitude_db / *_phase_deg
// fields; only S_i's phase (the API sends S_i complex and in dB) is taken from its [re, im] value.
import { dbDeg } from './bode.js';

export const RADIAL = ['x_D', 'y_D', 'x_ND', 'y_ND'];
export const INPUTS = [...RADIAL, 'z'];
export const FINISHED = new Set(['finished', 'completed', 'aborted', 'failed']);

/**
 * Whether progress `next` of an identification run is older than the `held` one. The progress of a
 * run comes from the stream (ident_progress) and from GET /api/identifications/{id}, which can arrive
 * late: an ended run never goes back to running, and otherwise the rig time elapsed orders them.
 */
export function olderProgress(next, held) {
  if (!held || !next || held.run_id !== next.run_id) return false;
  const ended = (p) => FINISHED.has(p.status);
  if (ended(held) !== ended(next)) return ended(held);
  const t = (p) => (Number.isFinite(p.rig_elapsed_s) ? p.rig_elapsed_s : -Infinity);
  return t(next) < t(held);
}

/**
 * Live per-experiment curve of one (output, input) pair from the finished points ("points" of
 * GET /api/runs/{id}/frf, or the ident_point messages): response Y_output/U_input.
 */
export function liveCurve(points, output, input) {
  const c = { f_hz: [], mag_db: [], phase_deg: [], coherence: [] };
  for (const p of points || []) {
    if (p.input !== input) continue;
    const r = (p.responses || []).find(x => x.output === output);
    if (!r) continue;
    c.f_hz.push(p.frequency_hz); c.mag_db.push(r.magnitude_db); c.phase_deg.push(r.phase_deg); c.coherence.push(r.coherence);
  }
  return c;
}

/**
 * Curves of element (output i, input j) of the stored estimate `frf` (the "frf" member):
 * quantity 'G' → measured plant and the design-model overlay; 'S_i' → measured input sensitivity.
 * Returns {measured, model} (model null for S_i). Axial input/output 'z' reads frf.axial.
 */
export function frfCurves(frf, output, input, quantity = 'G') {
  if (!frf) return { measured: null, model: null };
  if (input === 'z' || output === 'z') {
    const a = frf.axial;
    if (!a || output !== 'z' || input !== 'z' || quantity !== 'G') return { measured: null, model: null };
    return { measured: { f_hz: a.frequency_hz || [], mag_db: a.G_z_magnitude_db || [], phase_deg: a.G_z_phase_deg || [], coherence: a.coherence || [] }, model: null };
  }
  const i = RADIAL.indexOf(output), j = RADIAL.indexOf(input);
  if (i < 0 || j < 0) return { measured: null, model: null };
  const f = frf.frequency_hz || [];
  const at = (arr) => f.map((_, k) => (arr && arr[k] && arr[k][i] ? arr[k][i][j] : null));
  const coherence = at(frf.coherence);
  if (quantity === 'S_i') {
    const z = at(frf.S_i);
    return { measured: { f_hz: f, mag_db: at(frf.S_i_magnitude_db), phase_deg: z.map(v => (v ? dbDeg(v).deg : null)), coherence }, model: null };
  }
  return {
    measured: { f_hz: f, mag_db: at(frf.G_magnitude_db), phase_deg: at(frf.G_phase_deg), coherence },
    model: frf.G_model_magnitude_db ? { f_hz: f, mag_db: at(frf.G_model_magnitude_db), phase_deg: at(frf.G_model_phase_deg), coherence: null } : null,
  };
}

/** "1 min 05 s" from seconds. */
export function duration(s) {
  if (!Number.isFinite(s)) return '—';
  const t = Math.max(0, Math.round(s));
  return t >= 60 ? `${Math.floor(t / 60)} min ${String(t % 60).padStart(2, '0')} s` : `${t} s`;
}

/** Progress line of GET /api/identifications/{id} or an ident_progress message. */
export function progressText(p) {
  if (!p) return '';
  const pct = Number.isFinite(p.fraction) ? `${(p.fraction * 100).toFixed(0)} %` : '';
  const pts = p.records_planned ? `${p.records_published ?? 0}/${p.records_planned} points` : '';
  // A stepped sine reports the input and frequency it excites, a multisine the orthogonal block.
  const c = p.current;
  const cur = !c ? '' : Number.isFinite(c.block) ? `block ${c.block + 1} of ${c.blocks}`
    : `now ${c.input} at ${+Number(c.frequency_hz).toPrecision(4)} Hz`;
  const running = p.status === 'running';
  const times = running
    ? `elapsed ${duration(p.elapsed_s)} · time left ${duration(p.time_left_s)}` + (Number.isFinite(p.rig_time_left_s) ? ` (rig time left ${duration(p.rig_time_left_s)})` : '')
    : `took ${duration(p.elapsed_s)}`;
  const abort = p.abort_reason && p.abort_reason !== 'none' ? `abort: ${p.abort_reason}` : '';
  return [`#${p.run_id} ${p.status}${p.phase ? ' · ' + p.phase : ''}`, pct, pts, times, cur, abort, p.detail || ''].filter(Boolean).join(' · ');
}
