// Who is signed in (GET /api/whoami), who holds control (GET /api/control), and the rig state
// (GET /api/rig/state, refreshed by the stream's state messages and a 1 s poll). Decides, for every
// operator-only control, whether it is enabled and, if not, why.
//
// The rig state arrives from two sources with different delays: a REST answer computed before a
// state change can arrive after the stream has pushed the change. Every rig state carries the loop's
// rig time (`time_s`, and `counters.cycles`), and the one shown is always the newest by that clock:
// an older one, from whichever source, never replaces it.
import { get, post } from './api.js';
import { setPermission, refreshGuards } from './ui.js';

export const session = {
  who: null,          // {name, role, holds_control}
  control: null,      // {holder, lease_expires_in_s}
  rig: null,          // GET /api/rig/state
  listeners: new Set(),
  onChange(fn) { this.listeners.add(fn); return () => this.listeners.delete(fn); },
  changed() { for (const fn of this.listeners) { try { fn(this); } catch (e) { console.warn(e); } } refreshGuards(); },
};

/** Why a control of this kind is disabled right now, or null when it may be used. */
export function disabledReason(kind) {
  const w = session.who;
  if (!w) return 'not signed in';
  if (w.role !== 'operator') return 'viewer session: read-only (operators only)';
  if (kind === 'trip' || kind === 'operator') return null;   // operator role enough, no control needed
  if (!w.holds_control) {
    const h = session.control && session.control.holder;
    return h && h !== w.name ? `control held by ${h}` : 'take control first';
  }
  return null;
}
setPermission(disabledReason);

export async function refreshWho() {
  session.who = await get('/api/whoami');
  session.changed();
}
// The lease has no rig time: answers are ordered by when their request was sent instead, so the answer
// to a poll sent before "Take control" cannot put "control: free" back after it.
let controlAsked = 0, controlShown = 0;
async function askControl(request) {
  const n = ++controlAsked;
  const answer = await request();
  if (n < controlShown) return false;
  controlShown = n;
  session.control = answer;
  return true;
}
export async function refreshControl() {
  if (!(await askControl(() => get('/api/control')))) return;
  if (session.who) {
    const holds = !!session.control.holder && session.control.holder === session.who.name;
    if (holds !== session.who.holds_control) session.who = { ...session.who, holds_control: holds };
  }
  session.changed();
}
export async function takeControl() {
  await askControl(() => post('/api/control/take', {}));
  await refreshWho();
  await refreshControl();
}
export async function releaseControl() {
  await post('/api/control/release', {});
  await refreshWho();
  await refreshControl();
}

/**
 * Whether rig state `next` was computed before `held` by the loop's clock: `time_s` (rig seconds)
 * when both carry it, else `counters.cycles`. A state without either cannot be placed and counts as
 * older than one that has a stamp. Equal stamps are the same instant of the loop: not older.
 */
export function olderRigState(next, held) {
  if (!held) return false;
  const t = (s) => (Number.isFinite(s && s.time_s) ? s.time_s : null);
  const c = (s) => (Number.isFinite(s && s.counters && s.counters.cycles) ? s.counters.cycles : null);
  if (t(next) !== null && t(held) !== null) return t(next) < t(held);
  if (c(next) !== null && c(held) !== null) return c(next) < c(held);
  return (t(held) !== null || c(held) !== null);
}

// A restarted server starts its rig clock from zero again. Its first state is taken as it is once the
// old one's end was seen: the stream closed, or a rig-state request failed.
let rigClockContinues = true;
export function rigClockMayRestart() { rigClockContinues = false; }

/** Shows rig state `next` (merged into the held one when `merge`) unless it is older. */
function applyRig(next, merge) {
  if (rigClockContinues && olderRigState(next, session.rig)) return false;
  rigClockContinues = true;
  session.rig = merge ? { ...(session.rig || {}), ...next } : next;
  session.changed();
  return true;
}
/** GET /api/rig/state; returns the newest rig state known, which may be newer than this answer. */
export async function refreshRig() {
  let answer;
  try { answer = await get('/api/rig/state'); }
  catch (e) { rigClockMayRestart(); throw e; }
  applyRig(answer, false);
  return session.rig;
}
/** A rig state pushed by the stream. */
export function setRig(state) { applyRig(state, true); }
export function signOut() { session.who = null; session.control = null; session.rig = null; rigClockContinues = true; session.changed(); }
