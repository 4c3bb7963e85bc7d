// REST client: every request carries the Bearer token; every non-2xx answer becomes an ApiError that
// keeps the server's RFC 9457 problem detail (status, title, detail, and any extension members) intact,
// so the UI can show exactly what the server said.

const TOKEN_KEY = 'bc.token';

export class ApiError extends Error {
  constructor(problem) {
    super(`${problem.status ?? ''} ${problem.title ?? 'Error'}${problem.detail ? ': ' + problem.detail : ''}`);
    this.problem = problem;
    this.status = problem.status;
  }
}

export function token() { return sessionStorage.getItem(TOKEN_KEY); }
export function setToken(t) { if (t) sessionStorage.setItem(TOKEN_KEY, t); else sessionStorage.removeItem(TOKEN_KEY); }

async function problemFrom(res) {
  const type = res.headers.get('content-type') || '';
  let body = null;
  try { body = type.includes('json') ? await res.json() : { detail: (await res.text()).slice(0, 500) }; }
  catch { body = {}; }
  return { status: res.status, title: res.statusText || 'HTTP error', ...body };
}

/** Sends one request. `body` objects are sent as JSON. Returns parsed JSON (or null for 204). */
export async function request(method, path, body, { raw = false, signal } = {}) {
  const headers = { Accept: 'application/json, application/problem+json' };
  const t = token();
  if (t) headers.Authorization = `Bearer ${t}`;
  const init = { method, headers, signal };
  if (body !== undefined) { headers['Content-Type'] = 'application/json'; init.body = JSON.stringify(body); }
  let res;
  try { res = await fetch(path, init); }
  catch (e) {
    if (e.name === 'AbortError') throw e;
    throw new ApiError({ status: 0, title: 'Server unreachable', detail: `${method} ${path}: ${e.message}` });
  }
  if (!res.ok) {
    const p = await problemFrom(res);
    p.instance = p.instance || `${method} ${path}`;
    const err = new ApiError(p);
    if (res.status === 401) window.dispatchEvent(new CustomEvent('bc:unauthorized', { detail: p }));
    throw err;
  }
  if (raw) return res;
  if (res.status === 204) return null;
  const type = res.headers.get('content-type') || '';
  return type.includes('json') ? res.json() : res.text();
}

export const get = (p, o) => request('GET', p, undefined, o);
export const post = (p, b, o) => request('POST', p, b ?? {}, o);
export const put = (p, b, o) => request('PUT', p, b, o);

/** Query string from an object, skipping empty values. */
export function qs(params) {
  const u = new URLSearchParams();
  for (const [k, v] of Object.entries(params)) if (v !== undefined && v !== null && v !== '') u.set(k, v);
  const s = u.toString();
  return s ? `?${s}` : '';
}
