// Checks of the UI's pure functions, run inside headless Debian Chromium (the browser the UI runs
// in; web/ files are served to the page from disk through a Playwright route, no server needed):
// - the binary telemetry decoder against a frame built here byte by byte from docs/api.md's table;
// - min/max decimation keeps a one-sample spike and the window's extremes;
// - the pole-list parser (and its error naming the line);
// - the run-samples adapter (raw and decimated answers of GET /api/runs/{id}/samples);
// - the ordering of rig states, identification progress and storage figures from REST and the stream;
// - a run's samples state and the storage use in words;
// - the live strip chart (a drawn spike; an incrementally drawn chart equals one drawn in one go)
//   and the redraw rate under late animation frames.
import { launchChromium, serveWeb } from './chromium_harness.mjs';

// docs/api.md: u8 opcode 1, u8 version 1, u16 N, u32 M, u64 t0_ns, u32 period_ns, u32 seq,
// u16×N ids padded to 4 bytes, f32 × M × N sample-major. Little-endian.
function frame({ ids, t0_ns, period_ns, seq, rows }) {
  const n = ids.length, m = rows.length;
  const pad = Math.ceil((2 * n) / 4) * 4;
  const buf = Buffer.alloc(24 + pad + 4 * n * m);
  buf.writeUInt8(1, 0); buf.writeUInt8(1, 1); buf.writeUInt16LE(n, 2); buf.writeUInt32LE(m, 4);
  buf.writeBigUInt64LE(BigInt(t0_ns), 8); buf.writeUInt32LE(period_ns, 16); buf.writeUInt32LE(seq, 20);
  ids.forEach((id, c) => buf.writeUInt16LE(id, 24 + 2 * c));
  let off = 24 + pad;
  for (const row of rows) for (const v of row) { buf.writeFloatLE(v, off); off += 4; }
  return [...buf];
}
const frameBytes = frame({ ids: [2, 3, 9], t0_ns: 1_500_000_000n, period_ns: 500_000, seq: 7,
  rows: [[-3e-4, 1e-6, 1.97], [-2.9e-4, 2e-6, 2.5], [-2.8e-4, -1e-6, 3.25]] });

const browser = await launchChromium();
let failures = 0;
try {
  const page = await browser.context.newPage();
  const errors = [];
  page.on('pageerror', (e) => errors.push(e.message));
  page.on('console', (m) => { if (m.type() === 'error') errors.push(m.text()); });
  await serveWeb(page, 'http://units.local', '<!doctype html><main id="main"></main><div id="problems"></div>');
  // The API the step VI plan form reads: a request example that offers the excitation method, a model.
  const API = {
    '/api/openapi.json': { paths: { '/api/identifications': { post: { requestBody: { content: { 'application/json': {
      example: { method: 'multisine', f_min_hz: 1, f_max_hz: 750, points: 36, current_limit_a: 8 } } } } } } } },
    '/api/model': { id: 1, parameters: { drive_current_limit_a: 10, backup_clearance_m: 3e-4 } },
  };
  // GET /api/storage: the first answer is computed first but delivered 300 ms late.
  let storageAsked = 0;
  await page.route('http://units.local/api/storage', async (route) => {
    const n = ++storageAsked;
    if (n === 1) await new Promise(r => setTimeout(r, 300));
    await route.fulfill({ contentType: 'application/json', body: JSON.stringify({ used_bytes: n * 1000, budget_bytes: 2_000_000 }) });
  });
  await page.route('http://units.local/api/**', (route) => {
    if (new URL(route.request().url()).pathname === '/api/storage') return route.fallback();
    const body = API[new URL(route.request().url()).pathname];
    return body ? route.fulfill({ contentType: 'application/json', body: JSON.stringify(body) }) : route.fulfill({ status: 404, body: '' });
  });
  await page.goto('http://units.local/');
  const results = await page.evaluate(async (bytes) => {
    const out = [];
    const check = (name, ok, detail = '') => out.push({ name, ok: !!ok, detail });
    const { decodeTelemetry } = await import('/js/stream.js');
    const { RollingBuffer, decimateWindow } = await import('/js/plots.js');
    const { parsePoles } = await import('/js/pages/design.js');
    const { samplesToColumns } = await import('/js/pages/run.js');

    const b = decodeTelemetry(new Uint8Array(bytes).buffer);
    const f32 = (x) => Math.fround(x);
    check('decoder: header', b.ids.join() === '2,3,9' && b.m === 3 && b.seq === 7 && b.t0_s === 1.5 && Math.abs(b.period_s - 5e-4) < 1e-15, JSON.stringify({ ids: b.ids, m: b.m, seq: b.seq, t0: b.t0_s, p: b.period_s }));
    check('decoder: sample-major data', b.columns[0][0] === f32(-3e-4) && b.columns[1][1] === f32(2e-6) && b.columns[2][2] === f32(3.25), `${b.columns.map(c => Array.from(c)).join(' | ')}`);
    let threw = '';
    try { decodeTelemetry(new Uint8Array(bytes.slice(0, 30)).buffer); } catch (e) { threw = e.message; }
    check('decoder: truncated frame is refused', /bytes/.test(threw), threw);
    const bad = bytes.slice(); bad[0] = 2;
    threw = ''; try { decodeTelemetry(new Uint8Array(bad).buffer); } catch (e) { threw = e.message; }
    check('decoder: unknown opcode is refused', /opcode 2/.test(threw), threw);

    // 10 s at 2 kHz of a 1 µm sine with one 80 µm spike at t = 4.0005 s.
    const names = ['a', 'b'];
    const buf = new RollingBuffer(names, 20000);
    const m = 20000, ca = new Float32Array(m), cb = new Float32Array(m);
    for (let s = 0; s < m; s++) { ca[s] = 1e-6 * Math.sin(2 * Math.PI * 7 * s / 2000); cb[s] = s; }
    ca[8001] = 80e-6;
    buf.push({ names, t0_s: 0, period_s: 1 / 2000, m, columns: [ca, cb] });
    const d = decimateWindow(buf, names, 2, 6, 100, 1e6);
    const max = Math.max(...d[1]), min = Math.min(...d[1]);
    check('decimation: spike survives', Math.abs(max - 80) < 1e-3, `max ${max}`);
    check('decimation: minimum kept', Math.abs(min + 1) < 0.01, `min ${min}`);
    const idx = decimateWindow(buf, ['b'], 2, 6, 100, 1)[1];   // channel b = sample index
    check('decimation: window bounds', idx[0] === 4000 && idx[idx.length - 1] === 12000 && d[0].length === 200, `${idx[0]} … ${idx[idx.length - 1]}, ${d[0].length} points`);
    check('decimation: x ascending', d[0].every((x, i) => i === 0 || x > d[0][i - 1]));
    // Ring wrap-around: push 5 s more into the 10 s ring; the window [12, 14] must come from the new data.
    const more = 10000, ma = new Float32Array(more), mb = new Float32Array(more);
    for (let s = 0; s < more; s++) { ma[s] = 0; mb[s] = m + s; }
    buf.push({ names, t0_s: 10, period_s: 1 / 2000, m: more, columns: [ma, mb] });
    const w = decimateWindow(buf, names, 12, 14, 50, 1);
    check('decimation: ring wrap-around', w[2][0] === 24000 && w[2][w[2].length - 1] === 28000 && Math.abs(buf.latestTime() - 14.9995) < 1e-9, `${w[2][0]} … ${w[2][w[2].length - 1]}, latest ${buf.latestTime()}`);

    const p = parsePoles('0.98806\n0.95+0.01j\n 0.95 - 0.01i ;0.5');
    check('poles: parsed', p.length === 4 && p[0].re === 0.98806 && p[1].im === 0.01 && p[2].im === -0.01 && p[3].re === 0.5, JSON.stringify(p));
    threw = ''; try { parsePoles('0.9\nabc'); } catch (e) { threw = e.message; }
    check('poles: bad line named', /pole 2/.test(threw) && /abc/.test(threw), threw);

    const raw = samplesToColumns({ channels: [{ name: 'x_d_m', unit: 'm' }, { name: 'y_d_m', unit: 'm' }], decimated: false, t_s: [0, 0.1], values: [[1, 2], [3, 4]] });
    check('samples: raw', raw.t_s.join() === '0,0.1' && raw.x_d_m.join() === '1,2' && raw.y_d_m.join() === '3,4', JSON.stringify(raw));
    const dec = samplesToColumns({ channels: [{ name: 'x_d_m', unit: 'm' }], decimated: true, t_s: [0, 1], bucket_s: 1, min: [[-1, -2]], max: [[1, 2]] });
    check('samples: decimated buckets → min and max points', dec.t_s.join() === '0,0.5,1,1.5' && dec.x_d_m.join() === '-1,1,-2,2', JSON.stringify(dec));

    // ---- step VI: Bode helpers and the identification answers of docs/api.md ----
    const { dbDeg, unwrapDeg, sortCurve, bodePlot, alignPhases } = await import('/js/bode.js');
    const { liveCurve, frfCurves, progressText, duration } = await import('/js/ident_data.js');
    const j = dbDeg([0, 1]), h = dbDeg({ re: -0.1, im: 0 });
    check('bode: dB and degrees', Math.abs(j.db) < 1e-12 && Math.abs(j.deg - 90) < 1e-12 && Math.abs(h.db + 20) < 1e-12 && Math.abs(h.deg - 180) < 1e-12, JSON.stringify([j, h]));
    // A 3 ms delay: phase −360·f·τ, wrapped into (−180, 180]; unwrapping must give back the straight line.
    const fs = Array.from({ length: 60 }, (_, k) => 5 + 5 * k), tau = 3e-3;
    const wrapped = fs.map(f => { const x = -360 * f * tau; return x - 360 * Math.round(x / 360); });
    const un = unwrapDeg(wrapped);
    check('bode: phase unwrap recovers a delay', un.every((v, k) => Math.abs(v - (-360 * fs[k] * tau)) < 1e-9), `${un.slice(0, 6).map(v => v.toFixed(1))} …`);
    const curvesAligned = [{ f_hz: [10, 20], phase_deg: [-179, -181] }, { f_hz: [10, 20], phase_deg: [179, 178] }];
    alignPhases(curvesAligned);
    check('bode: curves a turn apart are aligned', curvesAligned[1].phase_deg.join() === '-181,-182' && curvesAligned[0].phase_deg.join() === '-179,-181', JSON.stringify(curvesAligned));
    const sc = sortCurve({ f_hz: [30, 10, 20], mag_db: [3, 1, 2], phase_deg: [-30, -10, -20], coherence: [0.3, 0.1, 0.2] });
    check('bode: curve sorted by frequency', sc.f_hz.join() === '10,20,30' && sc.mag_db.join() === '1,2,3' && sc.coherence.join() === '0.1,0.2,0.3', JSON.stringify(sc));
    const pts = [
      { input: 'x_D', frequency_hz: 10, responses: [{ output: 'x_D', magnitude_db: -90, phase_deg: -170, coherence: 0.99 }, { output: 'y_D', magnitude_db: -120, phase_deg: 10, coherence: 0.5 }] },
      { input: 'y_D', frequency_hz: 10, responses: [{ output: 'x_D', magnitude_db: -121, phase_deg: 11, coherence: 0.4 }] },
      { input: 'x_D', frequency_hz: 20, responses: [{ output: 'x_D', magnitude_db: -95, phase_deg: -175, coherence: 0.98 }] }];
    const lc = liveCurve(pts, 'x_D', 'x_D'), lc2 = liveCurve(pts, 'x_D', 'y_D');
    check('ident: live curve of one experiment and output', lc.f_hz.join() === '10,20' && lc.mag_db.join() === '-90,-95' && lc2.mag_db.join() === '-121', JSON.stringify([lc, lc2]));
    // G[f][out][in]: element (out i, in j) holds 10·i + j, so a transposition shows.
    const mat = (fn) => [0, 1].map(k => [0, 1, 2, 3].map(i => [0, 1, 2, 3].map(jj => fn(k, i, jj))));
    const frf = { frequency_hz: [100, 200], G_magnitude_db: mat((k, i, jj) => 10 * i + jj + 100 * k), G_phase_deg: mat((k, i, jj) => -(10 * i + jj)),
      coherence: mat(() => 0.9), G_model_magnitude_db: mat((k, i, jj) => 1000 + 10 * i + jj), G_model_phase_deg: mat(() => 0),
      S_i: mat((k, i, jj) => (i === jj ? [0, 2] : [1, 0])), S_i_magnitude_db: mat((k, i, jj) => (i === jj ? 6.02 : 0)) };
    const g = frfCurves(frf, 'y_ND', 'x_D', 'G');   // out 3, in 0
    check('ident: G element is G[f][out][in]', g.measured.mag_db.join() === '30,130' && g.measured.phase_deg.join() === '-30,-30' && g.model.mag_db.join() === '1030,1030', JSON.stringify(g));
    const si = frfCurves(frf, 'x_ND', 'x_ND', 'S_i');
    check('ident: S_i magnitude from the API, phase from [re, im]', si.measured.mag_db.join() === '6.02,6.02' && si.measured.phase_deg.every(v => Math.abs(v - 90) < 1e-12) && si.model === null, JSON.stringify(si));
    const pt = progressText({ run_id: 12, status: 'running', phase: 'sweep', fraction: 0.42, elapsed_s: 30.1, time_left_s: 75, rig_time_left_s: 41.4, records_published: 60, records_planned: 144, current: { input: 'y_D', frequency_hz: 88.1 } });
    check('ident: progress text', pt.includes('42 %') && pt.includes('60/144') && pt.includes('time left 1 min 15 s') && pt.includes('y_D at 88.1 Hz') && duration(5.4) === '5 s', pt);
    const pm = progressText({ run_id: 13, status: 'running', phase: 'sweep', fraction: 0.5, records_published: 56, records_planned: 112, current: { block: 2, blocks: 4 } });
    check('ident: progress text of a multisine names its block', pm.includes('block 3 of 4') && !pm.includes('undefined') && !pm.includes('NaN'), pm);
    // The plan form offers the method the API's example names; a multisine sends the four radial
    // inputs whatever was ticked, a stepped sine the ticked ones.
    const { identPlanForm } = await import('/js/pages/ident_plan_form.js');
    const form = identPlanForm();
    document.getElementById('main').append(form.node);
    const shown = (sel) => !form.node.querySelector(sel).closest('[hidden]');
    // The request example is read (the method row appears with it); at most 5 s.
    for (let waited = 0; !shown('#ident-method') && waited < 5000; waited += 20) await new Promise(r => setTimeout(r, 20));
    const msBody = form.body();
    const msView = [shown('#ident-method'), shown('#ident-inputs-fixed'), shown('#ident-in-z')];
    const sel = form.node.querySelector('#ident-method');
    form.node.querySelector('#ident-in-z').checked = true;
    const msWithZ = form.body();
    sel.value = 'stepped_sine'; sel.dispatchEvent(new Event('change'));
    const ssBody = form.body();
    check('ident plan form: method from the API example, multisine fixes the inputs, stepped sine sends the ticked ones',
      msView.join() === 'true,true,false' && msBody.method === 'multisine' && msBody.inputs.join() === 'x_D,y_D,x_ND,y_ND'
      && msWithZ.inputs.join() === 'x_D,y_D,x_ND,y_ND' && ssBody.method === 'stepped_sine' && ssBody.inputs.join() === 'x_D,y_D,x_ND,y_ND,z'
      && shown('#ident-in-z') && !shown('#ident-inputs-fixed'),
      JSON.stringify({ msView, msBody, msWithZ, ssBody }));
    form.node.remove();
    // The Bode charts are created once; updates go through setData (same uPlot instances afterwards).
    const host = document.getElementById('main');
    const bp = bodePlot({ idPrefix: 'ut', slots: [{ label: 'm', color: '#fff', points: true }, { label: 'model', color: '#f00', noCoherence: true }] });
    host.append(bp.node);
    const before = [...bp.node.querySelectorAll('.uplot')];
    bp.setCurves([lc, null]);
    bp.setCurves([{ f_hz: [100, 200], mag_db: [1, 2], phase_deg: [0, 1], coherence: [1, 1] }, { f_hz: [150], mag_db: [5], phase_deg: [0] }]);
    const after = [...bp.node.querySelectorAll('.uplot')];
    check('bode: three charts, reused across updates', before.length === 3 && after.length === 3 && after.every((n, k) => n === before[k]) && bp.node.dataset.points === '2', `${before.length} → ${after.length}, points ${bp.node.dataset.points}`);
    bp.destroy();

    // Lift-up metrics with metrics.requirements (shape of server/app/liftup_requirements.hpp): the
    // limit column and the verdict per row come from the server, each figure once.
    const { metricsTable } = await import('/js/traces.js');
    const tbl = metricsTable({ ends: [{ overshoot_m: 24e-6, final_error_m: 1e-6 }, { overshoot_m: 120e-6, final_error_m: 1e-6 }], pass: false, failures: ['ND overshoot_m 120 µm > 100 µm'],
      requirements: { overshoot_m: { limit: 1e-4, unit: 'm', comparison: '<=', source: 'rt default', ends: [{ end: 'D', value: 24e-6, pass: true }, { end: 'ND', value: 120e-6, pass: false }], pass: false },
        levitation: { limit: 'state levitating reached', source: 'sequencer', value: true, pass: true } } });
    const rowsOf = [...tbl.querySelectorAll('#metrics tbody tr')].map(r => [...r.children].map(c => c.textContent));
    const row = (name) => rowsOf.filter(r => r[0] === name);
    check('metrics: requirement rows carry limit and verdict', row('D · overshoot_m').length === 1 && row('D · overshoot_m')[0][2] === '≤ 100.00 µm' && row('D · overshoot_m')[0][3] === 'PASS'
      && row('ND · overshoot_m')[0][3] === 'FAIL' && row('levitation')[0][2] === 'state levitating reached' && row('D · overshoot_m')[0][4] === 'rt default', JSON.stringify(rowsOf));
    const nested = metricsTable({ samples: 1000, liftup: { ends: [{ overshoot_m: 24e-6 }, { overshoot_m: 30e-6 }], pass: true, failures: [],
      requirements: { overshoot_m: { limit: 1e-4, comparison: '<=', source: 'rt default', ends: [{ end: 'D', value: 24e-6, pass: true }, { end: 'ND', value: 30e-6, pass: true }], pass: true } } } });
    const nrows = [...nested.querySelectorAll('#metrics tbody tr')].map(r => r.children[0].textContent);
    check('metrics: a rig run\'s nested lift-up block is judged from its requirements', nrows.join('|') === 'D · overshoot_m|ND · overshoot_m|samples' && nested.querySelector('#metrics-overall').textContent === 'PASS', nrows.join('|'));
    check('metrics: figures without a requirement listed once, no limit', row('D · final_error_m').length === 1 && row('D · final_error_m')[0][2] === '—', JSON.stringify(rowsOf));
    // ---- ordering of what arrives from REST and the stream ----
    const { session, setRig, olderRigState, rigClockMayRestart } = await import('/js/session.js');
    check('rig order: an older time_s is older, an equal one is not',
      olderRigState({ time_s: 4.9 }, { time_s: 5 }) && !olderRigState({ time_s: 5 }, { time_s: 5 }) && !olderRigState({ time_s: 5.1 }, { time_s: 5 }));
    check('rig order: cycles when time_s is missing; unstamped is older than stamped',
      olderRigState({ counters: { cycles: 9 } }, { counters: { cycles: 10 } }) && olderRigState({ state: 'landed' }, { time_s: 1 }) && !olderRigState({ time_s: 1 }, null));
    setRig({ state: 'levitating', time_s: 12.5 });
    setRig({ state: 'lifting', time_s: 12.1 });   // computed before, arrived after
    const kept = session.rig.state;
    setRig({ state: 'landing', time_s: 13 });
    const moved = session.rig.state;
    rigClockMayRestart();                          // the stream closed: a restarted server may follow
    setRig({ state: 'landed', time_s: 0.2 });
    check('rig order: a late older state is ignored, a newer one shown, a restarted clock accepted',
      kept === 'levitating' && moved === 'landing' && session.rig.state === 'landed', `${kept} → ${moved} → ${session.rig.state}`);
    const { olderProgress } = await import('/js/ident_data.js');
    const pr = (status, t) => ({ run_id: 3, status, rig_elapsed_s: t });
    check('ident progress order: by rig time elapsed; an ended run never goes back to running',
      olderProgress(pr('running', 4), pr('running', 5)) && !olderProgress(pr('running', 6), pr('running', 5))
      && olderProgress(pr('running', 9), pr('completed', 8)) && !olderProgress(pr('completed', 8), pr('running', 9))
      && !olderProgress({ ...pr('running', 1), run_id: 4 }, pr('completed', 8)));

    const { storage, refreshStorage, useText, samplesState } = await import('/js/storage.js');
    const late = refreshStorage();                 // answered first, delivered last
    await new Promise(r => setTimeout(r, 50));
    await refreshStorage();
    const shownFirst = storage.figures.used_bytes;
    const lateApplied = await late;
    check('storage order: an answer to an earlier request never replaces a later one',
      shownFirst === 2000 && lateApplied === false && storage.figures.used_bytes === 2000, `${shownFirst} then ${storage.figures.used_bytes}`);
    check('storage use: used / budget, full from 90 %',
      useText({ used_bytes: 1_390_000, budget_bytes: 2_000_000 }).text === 'storage 1.39 MB / 2.00 MB (70 %)'
      && useText({ used_bytes: 1_800_000, budget_bytes: 2_000_000 }).full && !useText({ used_bytes: 1_790_000, budget_bytes: 2_000_000 }).full
      && useText({ used_bytes: 5, budget_bytes: null }).text === 'storage 5 B / unlimited', JSON.stringify(useText({ used_bytes: 1_390_000, budget_bytes: 2_000_000 })));
    const st = (r) => samplesState(r).state;
    check('samples state: full, decimated, evicted or deleted into the summary, none',
      st({ samples: 'full', sample_bytes: 1e6 }) === 'full' && samplesState({ samples: 'full', sample_bytes: 1_200_000 }).text === 'full rate · 1.20 MB'
      && st({ samples: 'decimated' }) === 'decimated' && st({ samples: 'summary', storage: { evicted: { bytes: 5 } } }) === 'evicted'
      && st({ samples: 'summary', storage: { deleted: { bytes: 5 } } }) === 'deleted' && st({ samples: 'none' }) === 'none',
      samplesState({ samples: 'summary', storage: { evicted: { bytes: 700000 } } }).text);

    // ---- live strip chart ----
    const { stripChart, niceRange } = await import('/js/strip_chart.js');
    const nr = niceRange(-1, 1), nr0 = niceRange(5, 5);
    check('strip: y range padded onto a 1-2-5 step', nr.lo === -1.5 && nr.hi === 1.5 && nr.step === 0.5 && nr0.lo < 5 && nr0.hi > 5, JSON.stringify([nr, nr0]));
    const sbuf = new RollingBuffer(['s'], 20000);
    const pushSine = (t0, n, spikeAt = -1) => {
      const col = new Float32Array(n);
      for (let k = 0; k < n; k++) col[k] = Math.sin(2 * Math.PI * (t0 + k / 2000)) + (k === spikeAt ? 5 : 0);
      sbuf.push({ names: ['s'], t0_s: t0, period_s: 1 / 2000, m: n, columns: [col] });
    };
    const opts = { title: 't', unit: 'u', buffer: sbuf, channels: [{ name: 's', label: 's', scale: 1, color: '#ff0000' }], initialWindow: 2 };
    const live = stripChart(opts), fresh = stripChart(opts);
    host.style.width = '700px';
    host.append(live.node, fresh.node);
    pushSine(0, 4000);
    live.draw();
    // Forty 20 ms blocks drawn one by one (each draw paints the new columns and moves the film),
    // with a one-sample spike in the 25th; then a chart drawn in one go from the same ring.
    for (let b = 0; b < 40; b++) { pushSine(2 + b * 0.02, 40, b === 25 ? 17 : -1); live.draw(); }
    fresh.draw();
    const pix = (sc) => sc.snapshot();
    const A = pix(live), B = pix(fresh);
    let differ = 0;
    let where = "";
    for (let k = 0; k < A.data.length; k += 4) if (A.data[k] !== B.data[k] || A.data[k + 1] !== B.data[k + 1] || A.data[k + 2] !== B.data[k + 2]) { differ++; if (!where) where = `first at x ${(k >> 2) % A.width}, y ${Math.floor((k >> 2) / A.width)}: ${A.data.slice(k, k + 3).join()} vs ${B.data.slice(k, k + 3).join()}`; }
    check('strip: drawn frame by frame equals drawn in one go', A.width === B.width && differ === 0, `${differ} of ${A.width * A.height} pixels differ${where ? ", " + where : ""}`);
    // The spike (sin + 5 at t = 2.5085 s) is the top of the drawing, at its value's row of the fitted
    // range (the sine alone would reach only the row of 1).
    const spike = Math.fround(Math.sin(2 * Math.PI * 2.5085) + 5), range = niceRange(-1, spike);
    const rowOf = (v) => (range.hi - v) / (range.hi - range.lo) * A.height;
    let top = A.height;   // the first row with a pixel of the trace's colour (#ff0000)
    for (let k = 0; k < A.data.length && top === A.height; k += 4) if (A.data[k] > 200 && A.data[k + 1] < 60 && A.data[k + 2] < 60) top = Math.floor((k >> 2) / A.width);
    check('strip: a one-sample spike is drawn at its value', Math.abs(top - rowOf(spike)) <= 1 && rowOf(1) - top > 50,
      `top drawn row ${top}, spike's row ${rowOf(spike).toFixed(1)}, row of 1: ${rowOf(1).toFixed(1)}`);
    live.destroy(); fresh.destroy(); live.node.remove(); fresh.node.remove();

    const { RedrawRate, FRAME_MS } = await import('/js/redraw_rate.js');
    const rr = new RedrawRate();
    // Samples arrive every 20 ms (the stream's 50 frames/s); the view asks for a frame once a redraw
    // is allowed (rr.wait), and the frame runs at the next vsync plus `late_ms`.
    let now = 0;
    const run = (seconds, late_ms, cost_ms) => {
      let redrawn = 0;
      const end = now + seconds * 1000;
      for (let block = now; block < end;) {
        const asked = block + rr.wait(block);
        const at = Math.ceil(asked / FRAME_MS + 1e-9) * FRAME_MS + late_ms;
        rr.frame(at, asked); rr.drew(cost_ms); redrawn++;
        block = Math.ceil(at / 20) * 20;   // the next block after the redraw
      }
      now = end;
      return redrawn / seconds;
    };
    const fast = run(3, 1, 0.5);
    const onTime = rr.divider;
    run(4, 2.5 * FRAME_MS, 0.5);                // every frame late: a busy machine
    const busy = rr.divider;
    const slow = run(2, 2.5 * FRAME_MS, 0.5);
    run(8, 1, 0.5);
    const backFast = rr.divider;
    run(3, 1, 6);                               // on time, but each redraw costs over a quarter of a frame
    check('redraw rate: every sample block on time, at most 7.5/s while frames are late or redraws costly, back after',
      onTime === 1 && fast > 45 && busy === 8 && slow <= 7.5 && backFast === 1 && rr.divider >= 2 && rr.maxRedrawsPerSecond <= 30,
      `${onTime} (${fast.toFixed(1)}/s) → ${busy} (${slow.toFixed(1)}/s) → ${backFast} → ${rr.divider}`);
    return out;
  }, frameBytes);
  for (const r of results) {
    console.log(`${r.ok ? 'ok  ' : 'FAIL'} ${r.name}${r.ok ? '' : ` — ${r.detail}`}`);
    if (!r.ok) failures++;
  }
  if (errors.length) { console.log(`FAIL browser errors: ${errors.join('; ')}`); failures++; }
} catch (e) {
  console.log(`FAIL ${e.stack || e.message}`);
  failures++;
} finally {
  await browser.close();
}
console.log(failures ? `${failures} failed` : 'all passed');
process.exit(failures ? 1 : 0);
