// Who is signed in (GET /api/whoami), who holds control (GET /api/control), and the rig state
// (GET /api/rig/state, refreshed by the stream's state messages and a 1 s poll). Decides, for every
// operator-only control, whether it is enabled and, if not, why.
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
export async function refreshControl() {
  session.control = await get('/api/control');
  if (session.who) {
    const holds = !!session.control.holder && session.control.holder === session.who.name;
    if (holds !== session.who.holds_control) session.who = { ...session.who, holds_control: holds };
  }
  session.changed();
}
export async function takeControl() {
  session.control = await post('/api/control/take', {});
  await refreshWho();
  await refreshControl();
}
export async function releaseControl() {
  await post('/api/control/release', {});
  await refreshWho();
  await refreshControl();
}
export async function refreshRig() {
  session.rig = await get('/api/rig/state');
  session.changed();
  return session.rig;
}
export function setRig(state) { session.rig = { ...(session.rig || {}), ...state }; session.changed(); }
export function signOut() { session.who = null; session.control = null; session.rig = null; session.changed(); }
