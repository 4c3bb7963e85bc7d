// Starts a real bc-server for the browser test: free loopback port, temp database, a temp server.json
// with fresh operator/viewer tokens (--server-config), the repository's config/ (machine, twin) and
// web/. Stops it with SIGTERM (clean shutdown: the rotor is landed or tripped) at the end.
import { spawn } from 'node:child_process';
import { mkdtempSync, readFileSync, writeFileSync, existsSync, rmSync } from 'node:fs';
import { createServer } from 'node:net';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { randomBytes } from 'node:crypto';

export function freePort() {
  return new Promise((resolve, reject) => {
    const s = createServer();
    s.unref();
    s.on('error', reject);
    s.listen(0, '127.0.0.1', () => { const { port } = s.address(); s.close(() => resolve(port)); });
  });
}

/** `settings`: further server.json keys (e.g. `storage`), over the repository's. */
export async function startServer({ repo, bin, log, web = process.env.BC_WEB_DIR || join(repo, 'web'), settings = {} }) {
  if (!existsSync(bin)) throw Object.assign(new Error(`bc-server not found at ${bin} (set BC_SERVER_BIN)`), { code: 'NO_SERVER' });
  const dir = mkdtempSync(join(tmpdir(), 'bc-browser-'));
  const port = await freePort();
  const tokens = { operator: randomBytes(16).toString('hex'), viewer: randomBytes(16).toString('hex') };
  const base = JSON.parse(readFileSync(join(repo, 'config', 'server.json'), 'utf8'));
  delete base._comment;
  const serverJson = {
    ...base,
    bind: '127.0.0.1', port, db: join(dir, 'bc.sqlite'), config_dir: join(repo, 'config'), web_dir: web,
    rig: 'sim',
    ...settings,
    tokens: [
      { name: 'e2e-operator', role: 'operator', token: tokens.operator },
      { name: 'e2e-viewer', role: 'viewer', token: tokens.viewer },
    ],
  };
  const serverConfig = join(dir, 'server.json');
  writeFileSync(serverConfig, JSON.stringify(serverJson, null, 2));
  // The repository's machine.json / rig-sim.json are used as they are; only server.json is ours.
  const args = ['--server-config', serverConfig, '--config', serverJson.config_dir, '--db', serverJson.db,
    '--port', String(port), '--bind', '127.0.0.1', '--web', serverJson.web_dir];
  const proc = spawn(bin, args, { cwd: repo, stdio: ['ignore', 'pipe', 'pipe'] });
  let output = '';
  const keep = (d) => { output += d; if (output.length > 200000) output = output.slice(-100000); if (log) process.stderr.write(`[server] ${d}`); };
  proc.stdout.on('data', keep);
  proc.stderr.on('data', keep);
  const exited = new Promise((resolve) => proc.on('exit', (code, signal) => resolve({ code, signal })));
  // A test that dies (an uncaught error) must not leave its server running.
  const orphanGuard = () => { if (proc.exitCode === null && proc.signalCode === null) proc.kill('SIGKILL'); };
  process.on('exit', orphanGuard);
  const url = `http://127.0.0.1:${port}`;
  const deadline = Date.now() + 20000;
  for (;;) {
    const early = await Promise.race([exited, new Promise(r => setTimeout(() => r(null), 150))]);
    if (early) throw new Error(`bc-server exited during start-up (${JSON.stringify(early)}):\n${output}`);
    try { const r = await fetch(`${url}/api/health`); if (r.ok) break; } catch { /* not listening yet */ }
    if (Date.now() > deadline) { proc.kill('SIGKILL'); throw new Error(`bc-server did not answer /api/health within 20 s:\n${output}`); }
  }
  return {
    url, port, tokens, dir, proc, output: () => output,
    async stop() {
      if (proc.exitCode === null && proc.signalCode === null) {
        proc.kill('SIGTERM');
        const r = await Promise.race([exited, new Promise(res => setTimeout(() => res(null), 15000))]);
        if (!r) { proc.kill('SIGKILL'); await exited; throw new Error('bc-server did not stop within 15 s of SIGTERM'); }
        if (!process.env.BC_KEEP_TMP) rmSync(dir, { recursive: true, force: true });
        return r;
      }
      if (!process.env.BC_KEEP_TMP) rmSync(dir, { recursive: true, force: true });
      return { code: proc.exitCode, signal: proc.signalCode };
    },
  };
}

/** startServer for a test: exits 77 (CTest SKIP) when the binary does not exist yet, or 1 under
 *  BC_REQUIRE_ALL_TESTS=1 (.ci/run), where lost coverage is a failure. */
export async function startServerOrSkip(options) {
  try { return await startServer(options); }
  catch (e) {
    if (e.code !== 'NO_SERVER') throw e;
    const required = process.env.BC_REQUIRE_ALL_TESTS === '1';
    console.log(`${required ? 'FAIL (BC_REQUIRE_ALL_TESTS=1 forbids skipping)' : 'SKIP'}: ${e.message}`);
    process.exit(required ? 1 : 77);
  }
}

/** Calls the REST API directly (used only to check what the UI did, never to do it for the UI). */
export async function api(server, role, method, path, body) {
  const r = await fetch(server.url + path, {
    method, headers: { Authorization: `Bearer ${server.tokens[role]}`, ...(body ? { 'Content-Type': 'application/json' } : {}) },
    body: body ? JSON.stringify(body) : undefined,
  });
  const text = await r.text();
  let json = null; try { json = JSON.parse(text); } catch { /* not JSON */ }
  return { status: r.status, json, text };
}


/** GET /api/rig/state as a viewer. */
export async function rigState(server) { return (await api(server, 'viewer', 'GET', '/api/rig/state')).json; }

/** The last trip of rig state `s` and the loop's timing counters, for failure messages ('' if none). */
export function tripCause(s) {
  return s && s.last_trip ? ` (trip cause ${s.last_trip.cause} at cycle ${s.last_trip.cycle}; overruns ${s.counters?.overruns}, late wake-ups ${s.counters?.late_wakeups})` : '';
}

/** Waits until the rig is in one of `states`; throws naming the state (and a trip's cause) if it is not
 *  within `ms`, or at once when it trips and tripped was not asked for. */
export async function waitRig(server, states, ms = 20000) {
  const end = Date.now() + ms;
  for (;;) {
    const s = await rigState(server);
    if (states.includes(s.state)) return s;
    if (Date.now() > end || (s.state === 'tripped' && !states.includes('tripped'))) {
      throw new Error(`rig state ${s.state}, expected ${states.join('|')} within ${ms} ms${tripCause(s)}`);
    }
    await new Promise(r => setTimeout(r, 50));
  }
}

/** Takes control, designs the e2e test's LQR (m_n 25 µm, u_max 2 A) and activates it; returns its id. */
export async function activateLqr(server) {
  const must = async (r, what) => { const a = await r; if (a.status >= 300) throw new Error(`${what}: ${a.status} ${a.text}`); return a.json; };
  await must(api(server, 'operator', 'POST', '/api/control/take', {}), 'take control');
  const design = await must(api(server, 'operator', 'POST', '/api/designs', { method: 'lqr', m_n: 25e-6, u_max_a: 2 }), 'design');
  await must(api(server, 'operator', 'POST', `/api/gainsets/${design.id}/activate`, {}), 'activate');
  return design.id;
}
