// The rig badge only moves forward. Every GET /api/rig/state answer is held back 400 ms before the
// page gets it (computed at once by the server, delivered late), as on a slow link or a loaded
// machine, while the stream pushes each state change as it happens. Through a lift-up and a landing
// the top bar's badge must walk landed → lifting → levitating → landing → landed without ever
// showing a state it had already left; a late answer computed before a change must not put the old
// state back.
// Exit 77 (CTest SKIP) when the server binary does not exist yet.
import { join } from 'node:path';
import { startServerOrSkip, waitRig, activateLqr } from './server_harness.mjs';
import { repo, launchChromium, watchedPage, signIn, go } from './chromium_harness.mjs';

const bin = process.env.BC_SERVER_BIN || join(repo, 'build', 'release', 'server', 'bc-server');
const DELAY_MS = 400;
const FORWARD = ['landed', 'lifting', 'levitating', 'landing', 'landed'];
const t0 = Date.now();
const log = (msg) => console.log(`[${((Date.now() - t0) / 1000).toFixed(1)} s] ${msg}`);

/** Index in FORWARD reached by walking the badge's states forward; throws at the first step back. */
function walkForward(states) {
  let at = 0;
  for (const s of states) {
    if (s === FORWARD[at]) continue;
    const next = FORWARD.indexOf(s, at + 1);
    if (next < 0) throw new Error(`badge went back to "${s}" after "${FORWARD[at]}" (${states.join(' → ')})`);
    at = next;
  }
  return at;
}

let server = null, chromium = null, page = null;
const errors = [];
try {
  server = await startServerOrSkip({ repo, bin, log: !!process.env.BC_E2E_SERVER_LOG });
  chromium = await launchChromium();
  page = await watchedPage(chromium.context, errors);
  let delayed = 0;
  await page.route('**/api/rig/state', async (route) => {
    if (route.request().method() !== 'GET') return route.continue();
    try {
      const answer = await route.fetch();          // computed by the server now…
      await new Promise(r => setTimeout(r, DELAY_MS));
      delayed++;
      await route.fulfill({ response: answer });   // …delivered to the page 400 ms later
    } catch { /* the page or the browser closed meanwhile */ }
  });
  // Every text the badge shows, in order (recorded in the page, so no change is missed between polls).
  await page.addInitScript(() => {
    window.__badge = [];
    new MutationObserver(() => {
      const b = document.getElementById('rig-state');
      if (b && b.textContent !== window.__badge[window.__badge.length - 1]) window.__badge.push(b.textContent);
    }).observe(document, { subtree: true, childList: true, characterData: true });
  });
  await signIn(page, server.url, server.tokens.operator);
  await page.click('#take-control');
  await page.waitForSelector('#release-control');
  await go(page, '#/dashboard', '#btn-liftup');
  await page.waitForFunction(() => document.querySelector('#rig-state').textContent === 'landed');
  await activateLqr(server);   // the UI holds control under the same operator name
  // Ramped off the backup bearings over 0.2 s.
  await page.selectOption('#liftup-profile', 'ramp');
  await page.fill('#liftup-ramp-s', '0.2');
  await page.waitForFunction(() => !document.querySelector('#btn-liftup').disabled);

  await page.click('#btn-liftup');
  await waitRig(server, ['levitating'], 20000);
  // Stay up long enough for late answers computed while lifting to arrive (at least two polls).
  await page.waitForTimeout(2500);
  await waitRig(server, ['levitating'], 1000);   // still up (a trip fails here, naming its cause)
  await page.waitForFunction(() => !document.querySelector('#btn-land').disabled);
  await page.click('#btn-land');
  await waitRig(server, ['landed'], 20000);
  await page.waitForTimeout(2500);
  const badge = await page.evaluate(() => window.__badge.filter(s => s !== '—'));
  log(`badge: ${badge.join(' → ')} (${delayed} rig-state answers delayed ${DELAY_MS} ms)`);
  const reached = walkForward(badge);
  if (reached !== FORWARD.length - 1) throw new Error(`badge did not reach the final "landed" (${badge.join(' → ')})`);
  if (!badge.includes('levitating')) throw new Error(`badge never showed levitating (${badge.join(' → ')})`);
  if (delayed < 4) throw new Error(`only ${delayed} rig-state answers went through the delay`);
  if (errors.length) throw new Error(`browser errors: ${errors.join('; ')}`);
  log('PASS');
} catch (e) {
  console.error(`FAIL: ${e.stack || e.message}`);
  if (page) console.error(`badge: ${await page.evaluate(() => window.__badge.join(' → ')).catch(() => '?')}; Land: "${await page.evaluate(() => document.querySelector('#btn-land')?.parentElement.querySelector('.why').textContent).catch(() => '?')}"`);
  if (server) console.error(`--- server output (tail) ---\n${server.output().slice(-2000)}`);
  process.exitCode = 1;
} finally {
  if (chromium) await chromium.close();
  if (server) await server.stop().catch((e) => { console.error(e.message); process.exitCode = 1; });
}
