// Live strip chart of some channels of a RollingBuffer, drawn the way an oscilloscope's roll mode
// is: one column per device pixel, each column the min/max band of the samples that fell into its
// slice of rig time. Columns are fixed to the rig clock (column k covers [k·Δ, (k+1)·Δ), Δ = window /
// width), so a finished column never changes: each redraw computes only the columns completed since
// the last one (the per-pixel decimation runs once per frame over the new samples, not per message)
// and paints just those.
//
// What the browser has to copy and composite each frame is kept small: the columns live on a film of
// narrow opaque canvas tiles (TILE_PX device px wide, background and value grid painted with the
// columns), and the film is moved left by a CSS transform. A redraw changes only the one or two tiles
// that received new columns; the compositor moves the rest. The whole plot is repainted only when the
// y range, the window or the size changes. The axes (value labels, time ticks relative to now) are a
// canvas of their own around the film, drawn only then too. Pause swaps in a uPlot chart of the window
// (drag to zoom, cursor readout), as PlotJuggler does.
import { el } from './ui.js';
import { COLORS, timePlot, decimateWindow } from './plots.js';

const MARGIN = { left: 58, right: 6, top: 6, bottom: 18 };   // CSS px around the plot area
const BACKGROUND = '#0d1013', GRID = '#263039', LABEL = '#9aa8b5';
const TILE_PX = 64;            // device px per film tile
const SHRINK_BELOW = 0.35;     // refit y when the data span falls below this share of the shown span
const REFIT_CHECK_MS = 500;
const READOUT_MS = 250;        // latest-value readout in the legend: 4 updates/s
const mod = (k, n) => ((k % n) + n) % n;

/** A range [lo, hi] around [dmin, dmax] (padded, on a 1-2-5 tick step) and its step. */
export function niceRange(dmin, dmax) {
  let span = dmax - dmin;
  if (!(span > 0)) span = Math.max(Math.abs(dmax) * 0.02, 1e-3);
  const raw = (span * 1.16) / 5;
  const mag = 10 ** Math.floor(Math.log10(raw));
  const step = [1, 2, 5, 10].map(m => m * mag).find(s => s >= raw);
  const mid = (dmin + dmax) / 2;
  const lo = Math.floor((Math.min(dmin, mid - span / 2) - span * 0.08) / step) * step;
  const hi = Math.ceil((Math.max(dmax, mid + span / 2) + span * 0.08) / step) * step;
  return { lo, hi, step };
}

/**
 * channels: [{name, label, scale, digits, color}] (one unit per chart: the first channel's scale).
 * Returns {node, draw() → whether anything was painted, invalidate(), setPaused(p), paused,
 * snapshot() → ImageData of the plot as shown, destroy()}. The caller drives draw() from its
 * animation frames and is asked for one (requestRedraw) when the window changes or the chart resumes.
 */
export function stripChart({ title, unit, buffer, channels, windows = [0.5, 1, 2, 5, 10], initialWindow = 2, height = 220, requestRedraw = () => {} }) {
  let windowS = initialWindow;
  let paused = false, frozen = null;
  const scale = channels[0]?.scale ?? 1;
  const colors = channels.map((c, i) => c.color || COLORS[i % COLORS.length]);
  const vIdx = channels.map(c => buffer.index.get(c.name));

  const axes = el('canvas.strip-axes');
  const film = el('div.strip-film');
  const plot = el('div.strip-plot', film);
  const area = el('div.strip', { style: `height:${height}px` }, axes, plot);
  const readouts = channels.map(() => el('span.mono', '—'));
  const legend = el('div.legend', channels.map((c, i) => el('span', el('i', { style: `background:${colors[i]}` }), `${c.label} `, readouts[i])));
  const sel = el('select', { onchange: () => { windowS = Number(sel.value); invalidate(); if (paused) showFrozen(); else requestRedraw(); } },
    windows.map(w => el('option', { value: String(w), selected: w === initialWindow }, `${w} s`)));
  const pauseBtn = el('button', { type: 'button', onclick: () => setPaused(!paused) }, 'Pause');
  const hint = el('span.hint', 'live');
  const frozenHost = el('div');
  const node = el('div.strip-chart', el('h3', `${title} (${unit})`), el('div.row', el('label', 'window ', sel), pauseBtn, hint), area, legend, frozenHost);
  const actx = axes.getContext('2d');

  // Geometry (device px), the film's tiles and the column cache (lo/hi per channel, slot k mod W + 1:
  // the columns shown and the one before them, which the first one joins).
  let W = 0, H = 0, dpr = 1, dt = 1, lo = [], hi = [];
  let tiles = [];              // [{canvas, ctx, j}]: tile j holds columns j·TILE_PX … (j+1)·TILE_PX − 1
  let jBase = 0;               // tile index placed at the film's origin
  let kLast = -Infinity;       // newest column computed and painted
  let yLo = 0, yHi = 1, yStep = 0.25, gridRows = [];
  let whole = true;            // next draw repaints everything
  let lastRefitCheck = 0, lastReadout = 0;

  function layout() {
    dpr = window.devicePixelRatio || 1;
    const cssW = Math.max(320, Math.floor(area.getBoundingClientRect().width || 600));
    const pw = cssW - MARGIN.left - MARGIN.right, ph = height - MARGIN.top - MARGIN.bottom;
    axes.width = Math.round(cssW * dpr); axes.height = Math.round(height * dpr);
    axes.style.width = `${cssW}px`; axes.style.height = `${height}px`;
    W = Math.round(pw * dpr); H = Math.round(ph * dpr);
    plot.style.cssText = `left:${MARGIN.left}px;top:${MARGIN.top}px;width:${pw}px;height:${ph}px`;
    // Enough tiles to cover the plot plus the partly filled newest one.
    tiles = Array.from({ length: Math.ceil(W / TILE_PX) + 1 }, () => {
      const canvas = el('canvas');
      canvas.width = TILE_PX; canvas.height = H;
      canvas.style.cssText = `width:${TILE_PX / dpr}px;height:${ph}px`;
      return { canvas, ctx: canvas.getContext('2d', { alpha: false }), j: NaN };
    });
    film.replaceChildren(...tiles.map(t => t.canvas));
    lo = channels.map(() => new Float32Array(W + 1));
    hi = channels.map(() => new Float32Array(W + 1));
    whole = true;
  }
  function invalidate() { dt = windowS / Math.max(1, W); whole = true; }

  /** Min/max of the samples of columns k0..k1 (into the cache); a column without samples is empty (+∞/−∞). */
  function computeColumns(k0, k1) {
    for (let k = k0; k <= k1; k++) { const s = mod(k, W + 1); for (let c = 0; c < vIdx.length; c++) { lo[c][s] = Infinity; hi[c][s] = -Infinity; } }
    const end = (k1 + 1) * dt;
    const { t, size } = buffer;
    for (let a = buffer.firstAtOrAfter(k0 * dt); a < size; a++) {
      const i = buffer.slot(a), ti = t[i];
      if (ti >= end) break;
      const k = Math.floor(ti / dt);
      if (k < k0) continue;
      const s = mod(k, W + 1);
      for (let c = 0; c < vIdx.length; c++) {
        const v = buffer.v[vIdx[c]][i];
        if (v < lo[c][s]) lo[c][s] = v;
        if (v > hi[c][s]) hi[c][s] = v;
      }
    }
  }
  /** Data extent (scaled) of columns k0..k1. */
  function extent(k0, k1) {
    let mn = Infinity, mx = -Infinity;
    for (let k = k0; k <= k1; k++) {
      const s = mod(k, W + 1);
      for (let c = 0; c < vIdx.length; c++) { if (lo[c][s] < mn) mn = lo[c][s]; if (hi[c][s] > mx) mx = hi[c][s]; }
    }
    return mn <= mx ? { mn: mn * scale, mx: mx * scale } : null;
  }
  function fit(e) {
    ({ lo: yLo, hi: yHi, step: yStep } = niceRange(e.mn, e.mx));
    gridRows = [];
    for (let v = Math.ceil(yLo / yStep) * yStep; v <= yHi + yStep * 1e-6; v += yStep) gridRows.push({ v, y: Math.min(H - 1, Math.round((yHi - v) / (yHi - yLo) * H)) });
    drawAxes();
  }

  /** The tile that holds column k (claimed, and its position set, if it held another). */
  function tileOf(k) {
    const j = Math.floor(k / TILE_PX);
    const t = tiles[mod(j, tiles.length)];
    if (t.j !== j) { t.j = j; t.canvas.style.transform = `translateX(${((j - jBase) * TILE_PX) / dpr}px)`; }
    return t;
  }
  /** Places the film so that column kLast is the plot's last pixel column. */
  function placeFilm() {
    const first = kLast - W + 1;   // the oldest column shown
    const base = Math.floor(first / TILE_PX);
    if (base !== jBase) {
      // Positions stay small numbers (relative to jBase) however long the view runs.
      jBase = base;
      for (const t of tiles) if (Number.isFinite(t.j)) t.canvas.style.transform = `translateX(${((t.j - jBase) * TILE_PX) / dpr}px)`;
    }
    film.style.transform = `translateX(${-(first - jBase * TILE_PX) / dpr}px)`;
  }
  /** Paints columns k0..k1 (background, grid, bands); joinFirst: column k0−1 is on screen, so k0's
   *  band reaches to it. */
  function paintColumns(k0, k1, joinFirst) {
    const ky = H / (yHi - yLo);
    for (let j = Math.floor(k0 / TILE_PX); j <= Math.floor(k1 / TILE_PX); j++) {
      const a0 = Math.max(k0, j * TILE_PX), a1 = Math.min(k1, (j + 1) * TILE_PX - 1);
      const { ctx } = tileOf(a0);
      const x0 = a0 - j * TILE_PX, w = a1 - a0 + 1;
      ctx.fillStyle = BACKGROUND; ctx.fillRect(x0, 0, w, H);
      ctx.fillStyle = GRID;
      for (const r of gridRows) ctx.fillRect(x0, r.y, w, 1);
      for (let c = 0; c < vIdx.length; c++) {
        const L = lo[c], Hh = hi[c];
        ctx.fillStyle = colors[c];
        ctx.beginPath();
        for (let k = a0; k <= a1; k++) {
          const s = mod(k, W + 1);
          let a = L[s], b = Hh[s];
          if (!(a <= b)) continue;   // no samples in this column
          // Join the previous column's band so a trace that moves faster than a pixel stays connected.
          const p = mod(s - 1, W + 1);
          if ((k > k0 || joinFirst) && L[p] <= Hh[p]) { if (a > Hh[p]) a = Hh[p]; if (b < L[p]) b = L[p]; }
          // Whole device pixels: no antialiased edges, so a column looks the same however it was painted.
          const yTop = Math.floor((yHi - b * scale) * ky), yBot = Math.ceil((yHi - a * scale) * ky);
          ctx.rect(k - j * TILE_PX, yTop, 1, Math.max(1, yBot - yTop));
        }
        ctx.fill();
      }
    }
  }
  function drawAxes() {
    const cw = axes.width, ch = axes.height;
    actx.setTransform(dpr, 0, 0, dpr, 0, 0);
    actx.clearRect(0, 0, cw, ch);
    const pw = W / dpr, ph = H / dpr, x0 = MARGIN.left, y0 = MARGIN.top;
    actx.font = '11px monospace'; actx.fillStyle = LABEL; actx.strokeStyle = GRID; actx.lineWidth = 1;
    actx.strokeRect(x0 - 0.5, y0 - 0.5, pw + 1, ph + 1);
    const digits = Math.max(0, -Math.floor(Math.log10(yStep) + 1e-9));
    for (const r of gridRows) actx.fillText((Math.abs(r.v) < yStep * 1e-6 ? 0 : r.v).toFixed(digits), 2, y0 + r.y / dpr + 4);
    const tStep = windowS / 4;
    for (let j = 0; j <= 4; j++) {
      const x = Math.round(x0 + pw - (j * tStep) / windowS * pw) + 0.5;
      actx.beginPath(); actx.moveTo(x, y0 + ph); actx.lineTo(x, y0 + ph + 4); actx.stroke();
      const label = j ? `−${+(j * tStep).toPrecision(3)} s` : 'now';
      actx.fillText(label, Math.min(x - 14, x0 + pw - 26), y0 + ph + 14);
    }
  }
  function readout(now) {
    if (now - lastReadout < READOUT_MS || !buffer.size) return;
    lastReadout = now;
    const i = buffer.slot(buffer.size - 1);
    channels.forEach((c, n) => { readouts[n].textContent = (buffer.v[vIdx[n]][i] * scale).toFixed(c.digits ?? 2); });
  }

  /** Brings the plot up to the buffer's newest sample. Returns whether anything was painted. */
  function draw(now = performance.now()) {
    if (paused || !node.isConnected || !buffer.size) return false;
    if (!W) { layout(); invalidate(); }
    const kDone = Math.floor(buffer.latestTime() / dt) - 1;   // newest column with all its samples
    const n = kDone - kLast;
    if (!whole && n === 0) return false;
    if (!whole && n > 0 && n < W) {
      computeColumns(kLast + 1, kDone);
      const e = extent(kLast + 1, kDone);
      // New data outside the shown range, or the signal shrunk well inside it: refit and repaint.
      let refit = e && (e.mn < yLo || e.mx > yHi);
      if (!refit && now - lastRefitCheck > REFIT_CHECK_MS) {
        lastRefitCheck = now;
        const all = extent(kDone - W + 1, kDone);
        const r = all && niceRange(all.mn, all.mx);
        refit = r && (all.mx - all.mn) < SHRINK_BELOW * (yHi - yLo) && (r.lo !== yLo || r.hi !== yHi);
      }
      if (!refit) {
        const from = kLast + 1;
        kLast = kDone;
        paintColumns(from, kDone, true);
        placeFilm();
        readout(now);
        return true;
      }
    }
    computeColumns(kDone - W, kDone);
    kLast = kDone;
    const e = extent(kDone - W + 1, kDone);
    if (e) fit(e);
    for (const t of tiles) t.j = NaN;
    jBase = Math.floor((kDone - W + 1) / TILE_PX);
    paintColumns(kDone - W + 1, kDone, true);
    placeFilm();
    whole = false; lastRefitCheck = now;
    readout(now);
    return true;
  }

  /** The plot as shown (the visible part of the film), for checks. */
  function snapshot() {
    const c = document.createElement('canvas');
    c.width = W; c.height = H;
    const g = c.getContext('2d');
    const first = kLast - W + 1;
    for (const t of tiles) if (Number.isFinite(t.j)) g.drawImage(t.canvas, t.j * TILE_PX - first, 0);
    return g.getImageData(0, 0, W, H);
  }

  function showFrozen() {
    if (frozen) frozen.destroy();
    const tEnd = buffer.latestTime();
    frozen = timePlot({ title, unit, height, series: channels.map((c, i) => ({ label: c.label, color: colors[i], digits: c.digits })) });
    frozenHost.replaceChildren(frozen.node);
    frozen.setData(decimateWindow(buffer, channels.map(c => c.name), tEnd - windowS, tEnd, Math.max(100, Math.floor(W / dpr / 2)), scale), true);
  }
  function setPaused(p) {
    paused = p;
    pauseBtn.textContent = p ? 'Resume' : 'Pause';
    hint.textContent = p ? 'paused — drag to zoom, double-click to reset' : 'live';
    area.hidden = p; legend.hidden = p;
    if (p) showFrozen();
    else { if (frozen) frozen.destroy(); frozen = null; frozenHost.replaceChildren(); whole = true; requestRedraw(); }
  }
  const ro = new ResizeObserver(() => {
    const w = Math.floor(area.getBoundingClientRect().width || 0);
    if (w && Math.abs(w - Math.round(axes.width / dpr)) > 2) { layout(); invalidate(); requestRedraw(); }
  });
  ro.observe(area);
  return {
    node, draw, snapshot, setPaused, get paused() { return paused; },
    invalidate() { whole = true; },
    destroy() { ro.disconnect(); if (frozen) frozen.destroy(); },
  };
}
