// Storage figures (GET /api/storage: the budget, its use, pins, evictions) and how a run's samples
// are shown (its `samples`, `pinned`, `sample_bytes`, `storage`; docs/api.md).
//
// The figures carry no rig time: answers are ordered by when their request was sent, as the control
// lease is, so an answer to a request sent before an eviction or a pin never replaces the answer to
// one sent after it. A `storage` event on the stream (an eviction, a pin, a recording stopped) asks
// again, so the figures follow every change without waiting for the poll.
import { get } from './api.js';

export const storage = {
  figures: null,        // the newest GET /api/storage answer
  listeners: new Set(),
  onChange(fn) { this.listeners.add(fn); return () => this.listeners.delete(fn); },
  changed() { for (const fn of this.listeners) { try { fn(this); } catch (e) { console.warn(e); } } },
};

let asked = 0, shown = 0;
/** GET /api/storage; an answer older (by request order) than the one shown is dropped. */
export async function refreshStorage() {
  const n = ++asked;
  const answer = await get('/api/storage');
  if (n < shown) return false;
  shown = n;
  storage.figures = answer;
  storage.changed();
  return true;
}
export function forgetStorage() { storage.figures = null; storage.changed(); }

/** 12 345 678 → "12.3 MB" (SI, as the server's own texts). */
export function bytesText(b) {
  if (!Number.isFinite(b)) return '—';
  const units = ['B', 'kB', 'MB', 'GB', 'TB'];
  let v = b, u = 0;
  while (Math.abs(v) >= 1000 && u < units.length - 1) { v /= 1000; u += 1; }
  return u === 0 ? `${v} B` : `${v.toFixed(v < 10 ? 2 : 1)} ${units[u]}`;
}

/** "used / budget" for the top bar; `full` when the use is at 90 % of the budget or more. */
export function useText(f) {
  if (!f) return { text: 'storage —', full: false };
  if (f.budget_bytes == null) return { text: `storage ${bytesText(f.used_bytes)} / unlimited`, full: false };
  const pct = f.budget_bytes > 0 ? (100 * f.used_bytes) / f.budget_bytes : 100;
  return { text: `storage ${bytesText(f.used_bytes)} / ${bytesText(f.budget_bytes)} (${pct.toFixed(0)} %)`, full: pct >= 90 };
}

/**
 * What a run holds, in words: {state, text}. state is the API's `samples`
 * (full | decimated | summary | none); a summary reads "evicted" or "deleted" by what happened.
 */
export function samplesState(run) {
  const s = run.samples || (run.sample_count ? 'full' : 'none');
  const st = run.storage || {};
  const bytes = Number.isFinite(run.sample_bytes) && run.sample_bytes > 0 ? ` · ${bytesText(run.sample_bytes)}` : '';
  if (s === 'summary') {
    const gone = st.evicted || st.deleted || {};
    const how = st.evicted ? 'evicted' : st.deleted ? 'deleted' : 'evicted';
    return { state: how, text: `${how} → summary${Number.isFinite(gone.bytes) ? ` (${bytesText(gone.bytes)} freed)` : ''}` };
  }
  if (s === 'full') return { state: 'full', text: `full rate${bytes}` };
  if (s === 'decimated') return { state: 'decimated', text: `decimated${bytes}` };
  return { state: 'none', text: st.deleted ? 'deleted' : 'none' };
}
