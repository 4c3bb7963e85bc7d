// WebSocket client of /api/stream (docs/api.md): authenticates with the bc.stream.v1 + bearer.<token>
// subprotocols, subscribes to named channels at a rate, decodes the binary telemetry blocks into
// per-channel Float32 columns, and re-emits the JSON text messages (state, event, job, dropped).
import { token } from './api.js';

const OPCODE_TELEMETRY = 0x01;

/** Decodes one binary telemetry frame. Throws on a malformed frame (named field, value). */
export function decodeTelemetry(buf) {
  const dv = new DataView(buf);
  if (buf.byteLength < 24) throw new Error(`telemetry frame too short: ${buf.byteLength} bytes`);
  const opcode = dv.getUint8(0);
  if (opcode !== OPCODE_TELEMETRY) throw new Error(`telemetry opcode ${opcode} unknown`);
  const version = dv.getUint8(1);
  if (version !== 1) throw new Error(`telemetry version ${version} unknown`);
  const n = dv.getUint16(2, true);
  const m = dv.getUint32(4, true);
  const t0_ns = dv.getBigUint64(8, true);
  const period_ns = dv.getUint32(16, true);
  const seq = dv.getUint32(20, true);
  const ids = new Array(n);
  for (let c = 0; c < n; c++) ids[c] = dv.getUint16(24 + 2 * c, true);
  const dataOff = 24 + Math.ceil((2 * n) / 4) * 4;
  if (buf.byteLength < dataOff + 4 * n * m) throw new Error(`telemetry frame: ${buf.byteLength} bytes < ${dataOff + 4 * n * m} for ${n}×${m}`);
  const columns = ids.map(() => new Float32Array(m));
  let off = dataOff;
  for (let s = 0; s < m; s++) for (let c = 0; c < n; c++) { columns[c][s] = dv.getFloat32(off, true); off += 4; }
  return { ids, m, t0_s: Number(t0_ns) * 1e-9, period_s: period_ns * 1e-9, seq, columns };
}

/**
 * One stream connection. on('telemetry', fn({names, t0_s, period_s, m, columns})), on('state'),
 * on('event'), on('job'), on('dropped'), on('status', fn({connected, detail})), and any other op by
 * its name (on('ident_point'), on('ident_progress')).
 */
export class Stream {
  constructor() {
    this.handlers = new Map();
    this.channels = [];        // from server_info: [{id, name, unit}]
    this.byId = new Map();
    this.wanted = null;        // {channels: [...names], rate_hz}
    this.ws = null;
    this.lastSeq = null;
    this.gaps = 0;
    this.closedByUs = false;
    this.retry = null;
  }
  on(kind, fn) { if (!this.handlers.has(kind)) this.handlers.set(kind, new Set()); this.handlers.get(kind).add(fn); return () => this.handlers.get(kind).delete(fn); }
  emit(kind, msg) { for (const fn of this.handlers.get(kind) || []) { try { fn(msg); } catch (e) { console.warn('stream handler', e); } } }

  connect() {
    this.closedByUs = false;
    const t = token();
    if (!t) return;
    const url = `${location.protocol === 'https:' ? 'wss' : 'ws'}://${location.host}/api/stream`;
    const ws = new WebSocket(url, ['bc.stream.v1', `bearer.${t}`]);
    ws.binaryType = 'arraybuffer';
    this.ws = ws;
    ws.onopen = () => this.emit('status', { connected: true });
    ws.onclose = (ev) => {
      if (this.ws !== ws) return;
      this.ws = null;
      this.emit('status', { connected: false, detail: ev.reason || `closed (${ev.code})` });
      if (!this.closedByUs) { clearTimeout(this.retry); this.retry = setTimeout(() => this.connect(), 2000); }
    };
    ws.onmessage = (ev) => {
      if (typeof ev.data === 'string') return this.onText(ev.data);
      let block;
      try { block = decodeTelemetry(ev.data); } catch (e) { console.warn(e.message); return; }
      if (this.lastSeq !== null && block.seq !== ((this.lastSeq + 1) >>> 0)) this.gaps += 1;
      this.lastSeq = block.seq;
      block.names = block.ids.map(id => (this.byId.get(id) || { name: `#${id}` }).name);
      this.emit('telemetry', block);
    };
  }
  onText(text) {
    let msg;
    try { msg = JSON.parse(text); } catch { console.warn('stream: non-JSON text message'); return; }
    switch (msg.op) {
      case 'server_info':
        this.channels = msg.channels || [];
        this.byId = new Map(this.channels.map(c => [c.id, c]));
        this.info = msg;
        this.emit('server_info', msg);
        if (this.wanted) this.sendSubscribe();
        break;
      case 'subscribed': this.subscribed = msg; this.emit('subscribed', msg); break;
      case 'state': this.emit('state', msg); break;
      case 'event': this.emit('event', msg.event || msg); break;
      case 'job': this.emit('job', msg.job || msg); break;
      case 'dropped': this.emit('dropped', msg); break;
      case 'error': console.warn('stream error:', msg.detail); this.emit('error', msg); break;
      // Any other op (ident_progress, ident_point, …) goes to whoever listens for it by name.
      default: if (typeof msg.op === 'string') this.emit(msg.op, msg); break;
    }
  }
  /** Replaces the subscription (kept across reconnects). */
  subscribe(channels, rate_hz) {
    this.wanted = { channels, rate_hz };
    this.lastSeq = null;
    this.sendSubscribe();
  }
  sendSubscribe() {
    if (this.ws && this.ws.readyState === WebSocket.OPEN && this.info && this.wanted) {
      this.ws.send(JSON.stringify({ op: 'subscribe', ...this.wanted }));
    }
  }
  unsubscribe() {
    this.wanted = null;
    if (this.ws && this.ws.readyState === WebSocket.OPEN) this.ws.send(JSON.stringify({ op: 'unsubscribe' }));
  }
  close() { this.closedByUs = true; clearTimeout(this.retry); if (this.ws) { const w = this.ws; this.ws = null; w.close(); } }
}

export const stream = new Stream();
