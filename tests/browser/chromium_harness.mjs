// Debian's Chromium driven through playwright-core, launched the one way every browser test and
// benchmark here launches it (headless, software rendering, fresh user-data dir, nothing downloaded),
// plus the helpers they share: serving web/ from disk without a server, signing in, and the CPU time
// of the browser's processes read from /proc.
import { createRequire } from 'node:module';
import { mkdtempSync, readFileSync, readdirSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { dirname, join, resolve, extname } from 'node:path';
import { fileURLToPath } from 'node:url';

export const repo = resolve(dirname(fileURLToPath(import.meta.url)), '..', '..');
const require = createRequire(join(repo, 'web', 'package.json'));
const { chromium } = require('playwright-core');

export const CHROMIUM_ARGS = ['--headless', '--no-sandbox', '--disable-gpu', '--disable-background-networking',
  '--disable-component-update', '--disable-sync', '--no-first-run'];

/** A persistent context in a fresh user-data dir; close() also removes the dir. */
export async function launchChromium({ viewport = { width: 1400, height: 1000 }, acceptDownloads = false, args = [] } = {}) {
  const userData = mkdtempSync(join(tmpdir(), 'bc-chromium-'));
  const context = await chromium.launchPersistentContext(userData, {
    executablePath: '/usr/bin/chromium', headless: true, viewport, acceptDownloads, args: [...CHROMIUM_ARGS, ...args],
  });
  return {
    context, userData,
    async close() { await context.close().catch(() => {}); rmSync(userData, { recursive: true, force: true }); },
  };
}

const TYPES = { '.js': 'text/javascript', '.css': 'text/css', '.html': 'text/html' };
/** Serves web/ (or webDir) from disk to `origin` (e.g. http://units.local) through a Playwright
 *  route; `/` is `html`. */
export async function serveWeb(page, origin, html, webDir = join(repo, 'web')) {
  await page.route(`${origin}/**`, (route) => {
    const path = new URL(route.request().url()).pathname;
    if (path === '/') return route.fulfill({ contentType: 'text/html', body: html });
    try { return route.fulfill({ contentType: TYPES[extname(path)] || 'application/octet-stream', body: readFileSync(join(webDir, path)) }); }
    catch { return route.fulfill({ status: 404, body: '' }); }
  });
}

/** A new page whose console errors and page errors are pushed to `errors` (a test fails on any),
 *  each prefixed by label() (e.g. the page's role and the test's step). */
export async function watchedPage(context, errors, label = () => 'page') {
  const page = await context.newPage();
  page.setDefaultTimeout(30000);   // generous: the test machine may be shared and loaded
  page.on('pageerror', (e) => errors.push(`${label()} page error: ${e.message}`));
  page.on('console', (m) => { if (m.type() === 'error') errors.push(`${label()} console error: ${m.text()} (${m.location().url || ''})`); });
  return page;
}

/** Signs in on the UI's login form and waits for the top bar to show the session. */
export async function signIn(page, url, tok) {
  await page.goto(url + '/');
  await page.waitForSelector('#login:not([hidden])');
  await page.fill('#login-token', tok);
  await page.click('#login-submit');
  await page.waitForSelector('#login[hidden]', { state: 'attached' });
  await page.waitForFunction(() => !document.querySelector('#session-role').textContent.includes('not signed in'));
}

/** Sets the hash route and waits for a selector of the new screen. */
export async function go(page, hash, readySelector) {
  await page.evaluate((h) => { location.hash = h; }, hash);
  if (readySelector) await page.waitForSelector(readySelector);
}

// ---- CPU time of the browser's processes ------------------------------------------------------------
const CLK_TCK = 100;   // USER_HZ of /proc/<pid>/stat on Linux
function procStat(pid) {
  const s = readFileSync(`/proc/${pid}/stat`, 'utf8');
  const f = s.slice(s.lastIndexOf(')') + 2).split(' ');   // fields from 3 (state) on
  return { ppid: Number(f[1]), cpu_s: (Number(f[11]) + Number(f[12])) / CLK_TCK };
}
/** CPU seconds so far of each thread of process `pid`, by thread name (threads of one name summed). */
export function threadCpuSeconds(pid) {
  const out = {};
  for (const tid of readdirSync(`/proc/${pid}/task`)) {
    try {
      const s = readFileSync(`/proc/${pid}/task/${tid}/stat`, 'utf8');
      const name = s.slice(s.indexOf('(') + 1, s.lastIndexOf(')'));
      const f = s.slice(s.lastIndexOf(')') + 2).split(' ');
      out[name] = (out[name] || 0) + (Number(f[11]) + Number(f[12])) / CLK_TCK;
    } catch { /* exited meanwhile */ }
  }
  return out;
}
/** User + system CPU seconds of process `pid` (all its threads) so far. */
export function processCpuSeconds(pid) { return procStat(pid).cpu_s; }
/**
 * The Chromium processes of the context started in `userData`: the browser (its command line names the
 * user-data dir) and its descendants, each with its --type (renderer, gpu-process, utility, zygote…)
 * and user+system CPU seconds so far.
 */
export function chromiumProcesses(userData) {
  const all = new Map();
  for (const name of readdirSync('/proc')) {
    if (!/^\d+$/.test(name)) continue;
    try {
      // Chromium rewrites its argv: the command line may come back as one space-separated string.
      const cmd = readFileSync(`/proc/${name}/cmdline`, 'utf8').replace(/\0/g, ' ');
      all.set(Number(name), { pid: Number(name), cmd, ...procStat(name) });
    } catch { /* exited meanwhile */ }
  }
  const root = [...all.values()].find(p => p.cmd.includes(`--user-data-dir=${userData}`) && !p.cmd.includes('--type='));
  if (!root) return [];
  const out = [];
  const walk = (pid) => {
    const p = all.get(pid);
    const type = (p.cmd.match(/--type=(\S+)/) || [null, 'browser'])[1];
    out.push({ pid, type, cpu_s: p.cpu_s });
    for (const c of all.values()) if (c.ppid === pid) walk(c.pid);
  };
  walk(root.pid);
  return out;
}
