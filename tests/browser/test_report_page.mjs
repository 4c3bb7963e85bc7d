// The "Commissioning report" page in headless Debian Chromium against a real bc-server on the twin:
// a gain set designed and activated and a simulated lift-up stored (over REST, as setup); a viewer
// opens the page, sees the server's report in the page (the simulated lift-up's run, the
// identification section missing), selects a run explicitly, and the report prints to an A4 PDF.
// Fails on any browser console error or page error. Exit 77 (CTest SKIP) without the server binary.
import { join } from 'node:path';
import { startServerOrSkip, api, activateLqr } from './server_harness.mjs';
import { repo, launchChromium, watchedPage, signIn, go } from './chromium_harness.mjs';

const bin = process.env.BC_SERVER_BIN || join(repo, 'build', 'release', 'server', 'bc-server');
const errors = [];
let step = 'start';
function check(cond, what) { if (!cond) throw new Error(`${step}: ${what}`); console.log(`ok   ${what}`); }

const server = await startServerOrSkip({ repo, bin });
let browser = null;
try {
  step = 'setup';
  const gsId = await activateLqr(server);
  const sim = await api(server, 'operator', 'POST', '/api/simulations/liftup', { gainset_id: gsId });
  check(sim.status === 201, `simulated lift-up stored (${sim.status})`);
  const simId = sim.json.run_id;

  step = 'report page';
  browser = await launchChromium();
  const page = await watchedPage(browser.context, errors, () => `viewer at ${step}`);
  await signIn(page, server.url, server.tokens.viewer);
  await go(page, '#/report', '#report-frame');
  const frame = page.frameLocator('#report-frame');
  await frame.locator('h1').waitFor();
  check((await frame.locator('h1').textContent()) === 'Commissioning report', 'the report shows in the page');
  const simText = await frame.locator('#run-liftup_sim').textContent();
  check(simText.includes(`Run ${simId} (liftup_sim, latest)`), `its simulated lift-up is run ${simId}, the latest`);
  check((await frame.locator('#run-identification .missing').textContent()).includes('no identification run is stored'),
    'the identification section says missing');
  check((await frame.locator('#gain_set').textContent()).includes(`Gain set ${gsId} `), `its gain set is the active one, ${gsId}`);

  step = 'explicit run';
  await page.selectOption('#report-run-liftup_sim', String(simId));
  await page.click('#btn-report-show');
  await frame.locator('#run-liftup_sim', { hasText: `Run ${simId} (liftup_sim, runs)` }).waitFor();
  check(true, 'a run chosen in the page is the report\'s (selected by runs)');

  step = 'print';
  const html = (await api(server, 'viewer', 'GET', `/api/reports/commissioning?runs=${simId}`)).text;
  const printPage = await watchedPage(browser.context, errors, () => `print at ${step}`);
  await printPage.setContent(html);
  const pdf = await printPage.pdf({ format: 'A4', printBackground: true });
  const pages = (pdf.toString('latin1').match(/\/Type\s*\/Page[^s]/g) || []).length;
  check(pdf.subarray(0, 5).toString() === '%PDF-' && pages >= 2, `the report prints to an A4 PDF (${pages} pages, ${pdf.length} bytes)`);
  check(errors.length === 0, `no browser console or page errors (${errors.join('; ')})`);
} catch (e) {
  console.error(`FAIL ${e.message}`);
  process.exitCode = 1;
} finally {
  if (browser) await browser.close();
  await server.stop();
}
