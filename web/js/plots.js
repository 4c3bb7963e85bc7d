// Plots. Recorded time series use uPlot (columnar data, min/max-decimated to about two points per
// pixel); the live traces are strip charts of their own (strip_chart.js). XY plots (orbits, z-plane) are drawn on a plain 2D canvas: a
// polyline of a few thousand points is far below a millisecond there, and a square canvas keeps the
// 1:1 aspect ratio an orbit needs.
import uPlot from '../vendor/uPlot.esm.js';
import { el } from './ui.js';

export const COLORS = ['#4fb3ff', '#ffb14f', '#7ee787', '#f778ba', '#d2a8ff', '#56d4dd', '#ff7b72', '#e3b341'];

// ---- rolling buffer ----------------------------------------------------------------------------------
/** Fixed-capacity ring of samples (time + one value per channel). */
export class RollingBuffer {
  constructor(names, capacity) {
    this.names = names;
    this.index = new Map(names.map((n, i) => [n, i]));
    this.cap = capacity;
    this.t = new Float64Array(capacity);
    this.v = names.map(() => new Float32Array(capacity));
    this.head = 0;   // next write
    this.size = 0;
  }
  clear() { this.head = 0; this.size = 0; }
  /** Appends one telemetry block {names, t0_s, period_s, m, columns}. A block older than the newest
   *  sample (a restarted server's clock) starts the ring afresh, so it stays in time order. */
  push(block) {
    if (this.size && block.t0_s < this.latestTime()) this.clear();
    const map = block.names.map(n => this.index.has(n) ? this.index.get(n) : -1);
    for (let s = 0; s < block.m; s++) {
      const h = this.head;
      this.t[h] = block.t0_s + s * block.period_s;
      for (let c = 0; c < map.length; c++) if (map[c] >= 0) this.v[map[c]][h] = block.columns[c][s];
      this.head = (h + 1) % this.cap;
      if (this.size < this.cap) this.size++;
    }
  }
  latestTime() { return this.size ? this.t[(this.head - 1 + this.cap) % this.cap] : 0; }
  /** Ring slot of the k-th oldest sample. */
  slot(k) { return (this.head - this.size + k + 2 * this.cap) % this.cap; }
  /** Age order (0 = oldest) of the first sample at or after time t; size when none. */
  firstAtOrAfter(t) {
    let lo = 0, hi = this.size;
    while (lo < hi) { const mid = (lo + hi) >> 1; if (this.t[this.slot(mid)] < t) lo = mid + 1; else hi = mid; }
    return lo;
  }
  /** Copies channel `name` (× scale) of the samples with t in [from, latest] into out; returns the count. */
  copyRecent(name, from, out, scale = 1) {
    const v = this.v[this.index.get(name)];
    let n = 0;
    for (let k = this.firstAtOrAfter(from); k < this.size && n < out.length; k++) out[n++] = v[this.slot(k)] * scale;
    return n;
  }
}

/**
 * Min/max decimation of a window into `buckets` buckets: returns uPlot data [x, ...series] with two
 * points per bucket (min then max), so peaks survive whatever the zoom.
 */
export function decimateWindow(buf, names, from, to, buckets, scale = 1) {
  const idx = names.map(n => buf.index.get(n));
  const width = (to - from) / buckets;
  const { cap, size } = buf;
  const start = buf.slot(0);
  const at = (k) => buf.t[(start + k) % cap];
  const first = buf.firstAtOrAfter(from);
  // Bucket of every sample once, then one tight loop per channel over the typed arrays.
  const n = size - first;
  const bucketOf = new Int32Array(n);
  let count = 0;
  for (let k = 0; k < n; k++) {
    const t = at(first + k);
    if (t > to) break;
    bucketOf[k] = Math.min(buckets - 1, Math.floor((t - from) / width));
    count++;
  }
  const used = new Uint8Array(buckets);
  for (let k = 0; k < count; k++) used[bucketOf[k]] = 1;
  const mins = new Float64Array(buckets), maxs = new Float64Array(buckets);
  const x = [];
  for (let b = 0; b < buckets; b++) if (used[b]) x.push(from + b * width, from + (b + 0.5) * width);
  const ys = [];
  for (const c of idx) {
    const v = buf.v[c];
    mins.fill(Infinity); maxs.fill(-Infinity);
    for (let k = 0; k < count; k++) {
      const val = v[(start + first + k) % cap], b = bucketOf[k];
      if (val < mins[b]) mins[b] = val;
      if (val > maxs[b]) maxs[b] = val;
    }
    const y = [];
    for (let b = 0; b < buckets; b++) if (used[b]) y.push(mins[b] * scale, maxs[b] * scale);
    ys.push(y);
  }
  return [x, ...ys];
}

// ---- uPlot time plot ------------------------------------------------------------------------------------
function chartWidth(host) { return Math.max(320, Math.floor(host.getBoundingClientRect().width || 600)); }

/**
 * A uPlot time-series chart. series: [{label, color}], unit: axis label. Zoom by dragging (x); double
 * click resets. Returns {node, plot, setData(data), resize()}.
 */
export function timePlot({ title, unit, series, height = 220, xLabel = 't (s)', onZoom } = {}) {
  const host = el('div.plot-wrap');
  const opts = {
    title, width: 600, height,
    scales: { x: { time: false } },
    cursor: { drag: { x: true, y: false, setScale: true } },
    legend: { live: true },
    axes: [
      { label: xLabel, stroke: '#9aa8b5', grid: { stroke: '#263039' }, ticks: { stroke: '#33404b' } },
      { label: unit, stroke: '#9aa8b5', grid: { stroke: '#263039' }, ticks: { stroke: '#33404b' }, size: 60 },
    ],
    series: [{ label: 't', value: (u, v) => v === null || v === undefined ? '—' : v.toFixed(4) },
      ...series.map((s, i) => ({ label: s.label, stroke: s.color || COLORS[i % COLORS.length], width: 1,
        value: (u, v) => v === null || v === undefined ? '—' : v.toFixed(s.digits ?? 2), points: { show: false } }))],
    hooks: { setScale: [(u, key) => { if (key === 'x' && onZoom) onZoom(u.scales.x.min, u.scales.x.max, u); }] },
  };
  const empty = [[], ...series.map(() => [])];
  const plot = new uPlot(opts, empty, host);
  const ro = new ResizeObserver(() => { const w = chartWidth(host); if (Math.abs(w - plot.width) > 2) plot.setSize({ width: w, height }); });
  ro.observe(host);
  return { node: host, plot, setData: (d, reset = true) => plot.setData(d, reset), destroy: () => { ro.disconnect(); plot.destroy(); } };
}

// ---- canvas XY plots --------------------------------------------------------------------------------------
function squareCanvas(px = 360, contextOptions = {}) {
  const c = el('canvas');
  const dpr = window.devicePixelRatio || 1;
  c.width = px * dpr; c.height = px * dpr;
  c.style.maxWidth = `${px}px`;
  const ctx = c.getContext('2d', contextOptions);
  ctx.scale(dpr, dpr);
  return { c, ctx, px };
}

/**
 * Orbit (x horizontal, y vertical, µm, 1:1) of one bearing end with the backup-clearance circle and
 * the ISO 14839-2 zone rings. rings: [{radius_um, label, color, dash}]. draw(xs_um, ys_um[, n]).
 * Grid and rings are an opaque canvas drawn once per scale. The trace is drawn on a small transparent
 * canvas laid over it, only as large as the box around the trace (in steps of SPRITE_STEP px) and
 * moved there by a transform, so a redraw makes the browser copy and composite a few thousand pixels
 * for a levitated rotor's orbit instead of the whole plot.
 */
const SPRITE_STEP = 32;
export function orbitPlot({ title, limit_um, rings }) {
  const back = squareCanvas(360, { alpha: false });
  const { px } = back, dpr = window.devicePixelRatio || 1;
  const sprite = el('canvas.orbit-trace');
  const ctx = sprite.getContext('2d');
  const readout = el('div.hint.mono', '—');
  const legend = el('div.legend', rings.map(r => el('span', el('i', { style: `background:${r.color}` }), `${r.label} ${r.radius_um.toFixed(0)} µm`)));
  const node = el('div.orbit', el('h3', title), el('div.orbit-stack', back.c, sprite), legend, readout);
  const pad = 28;
  let s = (px - 2 * pad) / (2 * limit_um);
  let spriteW = 0, spriteH = 0;   // CSS px
  const X = (x) => px / 2 + x * s;
  const Y = (y) => px / 2 - y * s;
  function background() {
    const b = back.ctx;
    b.fillStyle = '#0d1013'; b.fillRect(0, 0, px, px);
    b.strokeStyle = '#263039'; b.lineWidth = 1;
    const step = [1, 2, 5, 10, 20, 50, 100].find(st => limit_um / st <= 4) || 100;
    b.font = '10px monospace'; b.fillStyle = '#9aa8b5';
    for (let g = -Math.floor(limit_um / step) * step; g <= limit_um; g += step) {
      b.beginPath(); b.moveTo(X(g), Y(-limit_um)); b.lineTo(X(g), Y(limit_um)); b.stroke();
      b.beginPath(); b.moveTo(X(-limit_um), Y(g)); b.lineTo(X(limit_um), Y(g)); b.stroke();
      if (g !== 0) { b.fillText(String(g), X(g) - 10, px - 8); b.fillText(String(g), 2, Y(g) + 3); }
    }
    b.fillText('x (µm)', px - 44, px / 2 - 4); b.fillText('y (µm)', px / 2 + 4, 12);
    for (const r of rings) {
      b.strokeStyle = r.color; b.setLineDash(r.dash || []); b.lineWidth = r.width || 1;
      b.beginPath(); b.arc(X(0), Y(0), r.radius_um * s, 0, 2 * Math.PI); b.stroke();
      b.setLineDash([]);
    }
  }
  /** Draws the trace of the first n points; label: also update the readout and the data-* attributes. */
  function draw(xs, ys, n = Math.min(xs.length, ys.length), { label = true } = {}) {
    if (!n) { ctx.clearRect(0, 0, sprite.width, sprite.height); readout.textContent = 'no data'; return; }
    let x0 = Infinity, y0 = Infinity, x1 = -Infinity, y1 = -Infinity;
    for (let i = 0; i < n; i++) {
      const x = X(xs[i]), y = Y(ys[i]);
      if (x < x0) x0 = x; if (x > x1) x1 = x; if (y < y0) y0 = y; if (y > y1) y1 = y;
    }
    // The line's width and the marker's radius reach 5 px beyond the points; the box stays on the plot.
    x0 = Math.max(0, Math.floor(x0 - 5)); y0 = Math.max(0, Math.floor(y0 - 5));
    x1 = Math.min(px, Math.ceil(x1 + 5)); y1 = Math.min(px, Math.ceil(y1 + 5));
    const w = Math.min(px, Math.ceil((x1 - x0) / SPRITE_STEP) * SPRITE_STEP), h = Math.min(px, Math.ceil((y1 - y0) / SPRITE_STEP) * SPRITE_STEP);
    x0 = Math.min(x0, px - w); y0 = Math.min(y0, px - h);
    if (w !== spriteW || h !== spriteH) {
      spriteW = w; spriteH = h;
      sprite.width = Math.round(w * dpr); sprite.height = Math.round(h * dpr);
      // Sizes and offsets in cqw (hundredths of the plot's shown width): the plot may be shown smaller.
      sprite.style.width = `${(w / px) * 100}cqw`; sprite.style.height = `${(h / px) * 100}cqw`;
    } else ctx.setTransform(1, 0, 0, 1, 0, 0);
    ctx.clearRect(0, 0, sprite.width, sprite.height);
    ctx.setTransform(dpr, 0, 0, dpr, -x0 * dpr, -y0 * dpr);
    sprite.style.transform = `translate(${(x0 / px) * 100}cqw, ${(y0 / px) * 100}cqw)`;
    ctx.strokeStyle = '#4fb3ff'; ctx.lineWidth = 1.2;
    ctx.beginPath();
    for (let i = 0; i < n; i++) { const x = X(xs[i]), y = Y(ys[i]); if (i) ctx.lineTo(x, y); else ctx.moveTo(x, y); }
    ctx.stroke();
    const lx = xs[n - 1], ly = ys[n - 1];
    ctx.fillStyle = '#ffffff'; ctx.beginPath(); ctx.arc(X(lx), Y(ly), 3.5, 0, 2 * Math.PI); ctx.fill();
    if (!label) return;
    readout.textContent = `x ${lx.toFixed(1)} µm   y ${ly.toFixed(1)} µm   |r| ${Math.hypot(lx, ly).toFixed(1)} µm`;
    sprite.dataset.points = String(n);
    sprite.dataset.last = `${lx.toFixed(2)},${ly.toFixed(2)}`;
  }
  background();
  /** Changes the half-width of the view (µm); the next draw uses it. */
  function setLimit(l) { limit_um = l; s = (px - 2 * pad) / (2 * limit_um); background(); }
  return { node, draw, canvas: sprite, setLimit };
}

/**
 * z-plane map: unit circle, closed-loop poles (×), observer poles (○), optional open-loop poles (+).
 * groups: [{label, poles:[{re,im}], marker:'x'|'o'|'+', color}]. zoom: fit to the poles, else |z|≤1.1.
 */
export function zPlane({ title = 'z-plane' } = {}) {
  const { c, ctx, px } = squareCanvas(380);
  let zoom = true;
  let groups = [];
  const zoomBtn = el('button', { type: 'button', onclick: () => { zoom = !zoom; zoomBtn.textContent = zoom ? 'Whole unit circle' : 'Zoom to poles'; draw(groups); } }, 'Whole unit circle');
  const legend = el('div.legend');
  const node = el('div.zplane', el('div.row', el('h3', title), zoomBtn), c, legend);
  function draw(gs) {
    groups = gs;
    const all = gs.flatMap(g => g.poles);
    let cx = 0, cy = 0, half = 1.15;
    if (zoom && all.length) {
      const re = all.map(p => p.re), im = all.map(p => p.im);
      const x0 = Math.min(...re, 1), x1 = Math.max(...re, 1), y0 = Math.min(...im), y1 = Math.max(...im);
      cx = (x0 + x1) / 2; cy = (y0 + y1) / 2; half = Math.max(x1 - x0, y1 - y0, 1e-3) * 0.6;
    }
    const pad = 30, s = (px - 2 * pad) / (2 * half);
    const X = (x) => px / 2 + (x - cx) * s, Y = (y) => px / 2 - (y - cy) * s;
    ctx.clearRect(0, 0, px, px);
    ctx.strokeStyle = '#33404b'; ctx.lineWidth = 1;
    ctx.beginPath(); ctx.moveTo(0, Y(0)); ctx.lineTo(px, Y(0)); ctx.stroke();
    ctx.beginPath(); ctx.moveTo(X(0), 0); ctx.lineTo(X(0), px); ctx.stroke();
    ctx.strokeStyle = '#9aa8b5'; ctx.setLineDash([4, 3]);
    ctx.beginPath(); ctx.arc(X(0), Y(0), s, 0, 2 * Math.PI); ctx.stroke(); ctx.setLineDash([]);
    ctx.font = '10px monospace'; ctx.fillStyle = '#9aa8b5';
    ctx.fillText(`Re ${(cx - half).toPrecision(4)} … ${(cx + half).toPrecision(4)}`, 4, px - 6);
    ctx.fillText(`Im ±${half.toPrecision(3)}`, 4, 12);
    for (const g of gs) {
      ctx.strokeStyle = g.color; ctx.lineWidth = 1.5;
      for (const p of g.poles) {
        const x = X(p.re), y = Y(p.im), r = 4.5;
        ctx.beginPath();
        if (g.marker === 'o') ctx.arc(x, y, r, 0, 2 * Math.PI);
        else if (g.marker === '+') { ctx.moveTo(x - r, y); ctx.lineTo(x + r, y); ctx.moveTo(x, y - r); ctx.lineTo(x, y + r); }
        else { ctx.moveTo(x - r, y - r); ctx.lineTo(x + r, y + r); ctx.moveTo(x - r, y + r); ctx.lineTo(x + r, y - r); }
        ctx.stroke();
      }
    }
    legend.replaceChildren(...gs.map(g => el('span', el('i', { style: `background:${g.color}` }),
      `${g.marker === 'o' ? '○' : g.marker === '+' ? '+' : '×'} ${g.label} (${g.poles.length}, max |z| ${g.poles.length ? Math.max(...g.poles.map(p => Math.hypot(p.re, p.im))).toFixed(5) : '—'})`)));
  }
  draw([]);
  return { node, draw };
}
