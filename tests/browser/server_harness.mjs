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

export async function startServer({ repo, bin, log }) {
  if (!existsSync(bin)) throw Object.assign(new Error(`bc-server not found at ${bin} (set BC_SERVER_BIN)`), { code: 'NO_SERVER' });
  const dir = mkdtempSync(join(tmpdir(), 'bc-browser-'));
  const port = await freePort();
  const tokens = { operator: randomBytes(16).toString('hex'), viewer: randomBytes(16).toString('hex') };
  const base = JSON.parse(readFileSync(join(repo, 'config', 'server.json'), 'utf8'));
  delete base._comment;
  const serverJson = {
    ...base,
    bind: '127.0.0.1', port, db: join(dir, 'bc.sqlite'), config_dir: join(repo, 'config'), web_dir: join(repo, 'web'),
    rig: 'sim',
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

