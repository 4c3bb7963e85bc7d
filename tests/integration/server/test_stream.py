#!/usr/bin/env python3
"""bc-server as a real process: (1) a WebSocket client on a real TCP connection with a tiny
SO_RCVBUF subscribes to everything at full rate and stops reading; it must be told it lost frames,
while a full-rate client and several dashboard-rate clients get every frame in order, the loop's
overrun and dropped-telemetry counters and the recorder are unaffected, and the server's memory
stays bounded. (2) The CSV export of a long recorded run streams (chunked) with bounded server
memory, and its rows equal the stored samples read through /samples.

Helpers (HTTP, WebSocket framing, the server process) come from test_process.py."""
import argparse
import json
import os
import shutil
import socket
import struct
import sys
import tempfile
import threading
import time
import http.client

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import test_process as spt  # noqa: E402

OP, VIEW = spt.OP, spt.VIEW
check = spt.check
request = spt.request
WS_QUEUE_BYTES = 1 << 20  # the server's per-client send bound for this test (server.json)
# The loop on its 50 µs wall clock: real-time data rates (2.1 MB/s for all channels at 20 kHz).
# The virtual clock runs the twin ~15x faster than real time on this machine, which overloads the
# telemetry pump and the store regardless of clients, so it cannot show what a slow client does.
os.environ.setdefault("BC_RIG_CLOCK", "wall")  # spt.Server passes it as --rig-clock
RIG_CLOCK = os.environ["BC_RIG_CLOCK"]


def rss_bytes(pid):
    """Anonymous resident memory (heap, stacks): what a queue or a buffered body would grow.
    File-backed pages are left out on purpose: the store's read connections memory-map the
    database (1 GiB window), so reading 80 MB of chunks maps 80 MB of page cache into VmRSS
    without allocating anything."""
    with open(f"/proc/{pid}/status") as f:
        for line in f:
            if line.startswith("RssAnon:"):
                return int(line.split()[1]) * 1024
    raise RuntimeError("no RssAnon")


class RssSampler(threading.Thread):
    """Samples the server's resident set every 20 ms; .peak is the largest value seen."""

    def __init__(self, pid):
        super().__init__(daemon=True)
        self.pid, self.peak, self.stop_flag = pid, 0, threading.Event()

    def run(self):
        while not self.stop_flag.is_set():
            self.peak = max(self.peak, rss_bytes(self.pid))
            time.sleep(0.02)

    def stop(self):
        self.stop_flag.set()
        self.join()
        self.peak = max(self.peak, rss_bytes(self.pid))


def ws_open(rcvbuf=None):
    """An authenticated stream client; with rcvbuf, SO_RCVBUF is set before connecting (so the
    TCP window stays small: the server's kernel buffer fills quickly once the client stops)."""
    s = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    if rcvbuf:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, rcvbuf)
    s.settimeout(10)
    s.connect(("127.0.0.1", spt.PORT))
    import base64
    key = base64.b64encode(os.urandom(16)).decode()
    s.sendall((f"GET /api/stream HTTP/1.1\r\nHost: 127.0.0.1:{spt.PORT}\r\nUpgrade: websocket\r\n"
               f"Connection: Upgrade\r\nSec-WebSocket-Key: {key}\r\nSec-WebSocket-Version: 13\r\n"
               f"Sec-WebSocket-Protocol: bc.stream.v1, bearer.{VIEW}\r\n\r\n").encode())
    head = b""
    while b"\r\n\r\n" not in head:
        head += s.recv(1)  # byte by byte: nothing after the handshake is consumed here
    if b" 101 " not in head.split(b"\r\n")[0]:
        raise RuntimeError("upgrade refused: " + head.decode(errors="replace"))
    spt.LEFTOVER[s.fileno()] = b""
    op, data = spt.ws_recv(s)
    info = json.loads(data)
    assert info["op"] == "server_info", info
    return s, info


def parse_frame(data):
    op, ver, n, m, t0, period, seq = struct.unpack_from("<BBHIQII", data, 0)
    assert op == 1 and ver == 1, (op, ver)
    header = 24 + ((2 * n + 3) // 4) * 4
    assert len(data) == header + 4 * n * m, (len(data), header, n, m)
    return n, m, t0, period, seq


class Reader(threading.Thread):
    """Reads a stream client continuously, checks every frame is the next in sequence and starts
    where the previous one ended (t0 + M·period), and counts drop notices."""

    def __init__(self, name, sock, channels, rate_hz):
        super().__init__(daemon=True)
        self.name, self.sock = name, sock
        self.frames = self.samples = self.gaps = self.time_breaks = self.notices = 0
        self.errors = []
        self.stop_flag = threading.Event()
        self.last = None
        spt.ws_send_text(sock, json.dumps({"op": "subscribe", "channels": channels, "rate_hz": rate_hz}))
        while True:
            op, data = spt.ws_recv(sock)
            if op == 1 and json.loads(data)["op"] == "subscribed":
                self.subscribed = json.loads(data)
                self.counters_at_subscribe = rig_counters()
                break

    def run(self):
        try:
            while not self.stop_flag.is_set():
                op, data = spt.ws_recv(self.sock)
                if op == 2:
                    n, m, t0, period, seq = parse_frame(data)
                    if self.last is not None:
                        lseq, lt0, lm, lperiod = self.last
                        self.gaps += seq != lseq + 1
                        self.time_breaks += t0 != lt0 + lm * lperiod
                    self.last = (seq, t0, m, period)
                    self.frames += 1
                    self.samples += m
                elif op == 1:
                    msg = json.loads(data)
                    self.notices += msg.get("op") == "dropped"
        except Exception as e:  # noqa: BLE001 - reported as a failed check
            if not self.stop_flag.is_set():
                self.errors.append(repr(e))


def rig_counters():
    return request("GET", "/api/rig/state", token=VIEW)[1]["counters"]


def lift(gainset_id):
    state = request("GET", "/api/rig/state", token=VIEW)[1]
    if state["state"] == "tripped":
        request("POST", "/api/rig/reset", {}, token=OP)
    st, body, _, _ = request("POST", "/api/rig/liftup", {"gainset_id": gainset_id}, token=OP)
    check(st == 202, f"lift-up accepted ({st} {body})")
    for _ in range(100):
        if request("GET", "/api/rig/state", token=VIEW)[1]["state"] == "levitating":
            break
        time.sleep(0.1)
    return body.get("run_id")


def land_and_wait(run_id):
    request("POST", "/api/rig/land", {}, token=OP)
    for _ in range(300):
        run = request("GET", f"/api/runs/{run_id}", token=VIEW)[1]
        if run["status"] != "running":
            return run
        time.sleep(0.1)
    return request("GET", f"/api/runs/{run_id}", token=VIEW)[1]


def slow_socket_check(server, gainset_id, stall_s):
    run_id = lift(gainset_id)
    # The full-rate reader takes 4 channels (320 kB/s of loop time): a Python thread keeps up with
    # that even when the virtual clock runs the loop ~15x faster than real time (an 8-channel
    # reader fell behind its 1 MiB queue there); the slow client asks for all 26 channels.
    full_channels = ["x_d_m", "y_d_m", "x_nd_m", "y_nd_m"]
    readers = [Reader("full", ws_open()[0], full_channels, 20000)]
    for i in range(4):
        readers.append(Reader(f"dash{i}", ws_open()[0], ["x_d_m", "y_d_m", "x_nd_m", "y_nd_m"], 1000))
    for r in readers:
        r.start()
    time.sleep(0.5)
    # baseline: the same readers for the same time without the slow client (RSS sampled as below)
    base0 = rig_counters()
    base_rss0 = rss_bytes(server.proc.pid)
    base_sampler = RssSampler(server.proc.pid)
    base_sampler.start()
    time.sleep(stall_s)
    base_sampler.stop()
    base1 = rig_counters()
    # On a loaded machine the supervisor may have tripped the twin on overruns by now (the
    # recording then closed); lift again so that a recording runs through the stall.
    state = request("GET", "/api/rig/state", token=VIEW)[1]["state"]
    if state != "levitating":
        print(f"note: rig {state} after the baseline; lifting again")
        run_id = lift(gainset_id)
    slow, _ = ws_open(rcvbuf=4096)
    spt.ws_send_text(slow, json.dumps({"op": "subscribe", "channels": "all", "rate_hz": 20000}))
    before = rig_counters()
    rss0 = rss_bytes(server.proc.pid)
    sampler = RssSampler(server.proc.pid)
    sampler.start()
    stall_ns = (time.time_ns(), time.time_ns() + int(stall_s * 1e9))
    time.sleep(stall_s)  # the slow client reads nothing meanwhile
    sampler.stop()
    after = rig_counters()
    # now read the slow client again: its queued frames, the drop notice(s), then the newest
    # frames, whose sequence numbers jump over the dropped ones. Notices come at most once a
    # second and cover every drop before them, so once the client keeps up, the told total catches
    # up with the gaps within about a second: read until it has (and a second without a new gap).
    slow.settimeout(5)
    seqs, notices = [], []
    missing = told = 0
    last_gap = time.time()
    deadline = time.time() + 20.0
    while time.time() < deadline and not (missing > 0 and told == missing and time.time() - last_gap > 1.2):
        op, data = spt.ws_recv(slow)
        if op == 2:
            seq = parse_frame(data)[4]
            if seqs and seq != seqs[-1] + 1:
                missing += seq - seqs[-1] - 1
                last_gap = time.time()
            seqs.append(seq)
        elif op == 1 and json.loads(data).get("op") == "dropped":
            notices.append(json.loads(data))
            told += notices[-1]["frames"]
    slow.close()
    for r in readers:
        r.stop_flag.set()
    c_end = rig_counters()
    time.sleep(0.3)
    for r in readers:
        r.sock.close()
        r.join(timeout=5)
    check(told > 0, f"slow real-socket client told it lost frames ({len(notices)} notices, {told} frames: {notices[:2]})")
    check(seqs and seqs[0] == 0 and missing > 0 and missing == told,
          f"slow client's frame sequence skips exactly the reported frames ({missing} missing of "
          f"{len(seqs) + missing} from sequence {seqs[0] if seqs else None}; {told} reported)")
    # Every cycle's sample reaches every client (sequence without gaps = none of its frames was
    # dropped; samples ≈ cycles / decimation over its lifetime, ± the frames in flight at the ends).
    # Frame start times are not checked for continuity: a late cycle on the wall clock is a jump
    # in loop time by design (docs/server.md), so t0 + M·period need not equal the next t0.
    # `cycles` is the loop's deadline index: a skipped deadline (overrun) counts, but makes no sample.
    for r in readers:
        c0 = r.counters_at_subscribe
        loop_samples = (c_end["cycles"] - c0["cycles"]) - (c_end["overruns"] - c0["overruns"])
        expected = loop_samples / r.subscribed["decimation"]
        check(not r.errors and r.frames > 10 and r.gaps == 0 and r.notices == 0 and
              abs(r.samples - expected) <= 0.01 * expected + 3 * r.subscribed["samples_per_frame"],
              f"{r.name} client ({r.subscribed['rate_hz']:.0f} Hz, {len(r.subscribed['channels'])} ch): "
              f"{r.frames} frames, {r.samples} samples of ~{expected:.0f} (loop samples / decimation), in order "
              f"({r.gaps} sequence gaps, {r.notices} drop notices, {r.errors})")
    d_over = after["overruns"] - before["overruns"]
    d_drop = after["dropped_telemetry"] - before["dropped_telemetry"]
    cycles = after["cycles"] - before["cycles"]
    b_over = base1["overruns"] - base0["overruns"]
    b_drop = base1["dropped_telemetry"] - base0["dropped_telemetry"]
    b_cycles = base1["cycles"] - base0["cycles"]
    # Same phase length, same other clients: the stalled client must not add overruns or ring drops
    # (slack: 1 % of the cycles, for a shared machine whose background load changes between phases:
    # on the team's 2-vCPU VM at load ~11 the wall-clock loop misses 1.5-3.5 % of its deadlines in
    # either phase).
    slack = 0.01 * max(cycles, b_cycles)
    check(cycles > 0 and d_over <= b_over + slack and d_drop <= b_drop + slack,
          f"loop unaffected by the stalled client ({RIG_CLOCK} clock, load {os.getloadavg()[0]:.1f}): "
          f"{stall_s} s without it: {b_cycles} cycles, {b_over} overruns, {b_drop} dropped telemetry; "
          f"with it stalled: {cycles} cycles, {d_over} overruns, {d_drop} dropped telemetry")
    # The stalled client may hold its send bound (1 MiB) plus the frame being written; an unbounded
    # queue would hold all it was sent, 26 channels × 4 B × 20 kHz × stall_s (12.5 MB in 6 s).
    # Compared with the same phase without it, so the recorder's and allocator's own growth cancel.
    growth = sampler.peak - rss0
    base_growth = max(0, base_sampler.peak - base_rss0)
    bound = base_growth + 3 * WS_QUEUE_BYTES
    unbounded = 26 * 4 * 20000 * stall_s
    check(growth < bound and bound < 0.5 * unbounded,
          f"server RSS bounded while the client stalled: {rss0 / 2**20:.1f} MiB → peak {sampler.peak / 2**20:.1f} MiB "
          f"(+{growth / 2**20:.1f} MiB; same phase without it +{base_growth / 2**20:.1f} MiB; bound "
          f"{bound / 2**20:.1f} MiB = that + 3 × the {WS_QUEUE_BYTES >> 20} MiB send bound; an unbounded queue "
          f"would add {unbounded / 2**20:.1f} MiB)")
    run = land_and_wait(run_id)
    m = run["metrics"]
    # completed, or failed by a supervisor trip (overruns on a loaded machine): either way every
    # sample the recorder took is stored, and the recording overlapped the stall (how much is said).
    ended = run.get("ended_ns") or 0
    overlap = max(0, min(ended, stall_ns[1]) - max(run["started_ns"], stall_ns[0])) / (stall_ns[1] - stall_ns[0])
    check(run["status"] in ("completed", "failed") and m.get("chunks_dropped") == 0 and
          run["sample_count"] == m.get("samples") and overlap > 0 and
          run["chunk_count"] == (run["sample_count"] + 1999) // 2000,
          f"recorder unaffected: run {run_id} {run['status']} {run.get('status_detail', '')!r}, "
          f"{run['sample_count']} samples in {run['chunk_count']} chunks, chunks_dropped "
          f"{m.get('chunks_dropped')}; recording covered {overlap:.0%} of the stall")
    req = m.get("liftup", {}).get("requirements", {})
    check("peak_current_a" in req and req["peak_current_a"]["source"].startswith("config/machine.json") and
          m["liftup"]["pass"] == all(v["pass"] for v in req.values()),
          f"step V run metrics.liftup.requirements with limit sources ({sorted(req)})")
    return run


def csv_export_check(server, run):
    """Streams the export of the long run while sampling the server's RSS; checks the rows
    against /samples (an independent read path) over several windows."""
    run_id, n = run["id"], run["sample_count"]
    conn = http.client.HTTPConnection("127.0.0.1", spt.PORT, timeout=60)
    rss0 = rss_bytes(server.proc.pid)
    sampler = RssSampler(server.proc.pid)
    sampler.start()
    t_start = time.time()
    conn.request("GET", f"/api/runs/{run_id}/export?format=csv", headers={"Authorization": "Bearer " + VIEW})
    res = conn.getresponse()
    check(res.status == 200 and res.getheader("Transfer-Encoding", "") == "chunked",
          f"export answers 200 with a chunked body ({res.status}, {res.getheader('Transfer-Encoding')})")
    header = res.readline().decode().rstrip("\n").split(",")
    names = [h.split(" [")[0] for h in header[2:]]
    # keep three windows of 500 rows (by position) to compare, count the rest
    windows = [(0, 500), (n // 2, n // 2 + 500), (n - 500, n)]
    kept = {w: [] for w in windows}
    rows = total_bytes = 0
    last_idx = -1
    order_ok = True
    while True:
        line = res.readline()
        if not line:
            break
        total_bytes += len(line)
        idx = int(line[:line.index(b",")])
        order_ok = order_ok and idx > last_idx  # sample indexes increase (gaps only if dropped)
        last_idx = idx
        for w in windows:
            if w[0] <= rows < w[1]:
                kept[w].append(line.decode().rstrip("\n").split(","))
        rows += 1
    elapsed = time.time() - t_start
    conn.close()
    sampler.stop()
    growth = sampler.peak - rss0
    check(rows == n and order_ok, f"export has every stored sample once, in order ({rows} rows of {n})")
    check(growth < 24 << 20,
          f"export of {total_bytes / 2**20:.0f} MiB streamed with bounded memory: anonymous RSS "
          f"{rss0 / 2**20:.1f} → peak {sampler.peak / 2**20:.1f} MiB (+{growth / 2**20:.1f} MiB) in {elapsed:.1f} s")
    # /samples (the store's range query, another read path) over each window's time span must
    # return exactly those rows' samples
    mismatches = 0
    started = run["started_ns"]
    for w, rows_kept in kept.items():
        t_first, t_last = int(rows_kept[0][1]), int(rows_kept[-1][1])
        st, smp, _, _ = request("GET", f"/api/runs/{run_id}/samples?from={(t_first - started) / 1e9 - 1e-8:.9f}"
                                      f"&to={(t_last - started) / 1e9 + 1e-8:.9f}&max_points=100000", token=VIEW)
        if st != 200 or smp["decimated"] or len(smp["t_s"]) != len(rows_kept):
            mismatches += 1
            print(f"window {w}: {st} {len(smp.get('t_s', [])) if smp else None} samples vs {len(rows_kept)} rows")
            continue
        chan_index = [x["name"] for x in smp["channels"]]
        for k, row in enumerate(rows_kept):
            for c, name in enumerate(names):
                ch = chan_index.index(name)
                v_csv = struct.unpack("<f", struct.pack("<f", float(row[2 + c])))[0]
                v_db = struct.unpack("<f", struct.pack("<f", smp["values"][ch][k]))[0]
                mismatches += v_csv != v_db
    check(mismatches == 0, f"CSV rows equal the stored samples in 3 windows of 500 samples × {len(names)} "
                           f"channels ({mismatches} mismatches)")
    # a client that goes away mid-export does not break the server
    s = socket.create_connection(("127.0.0.1", spt.PORT), timeout=10)
    s.sendall(f"GET /api/runs/{run_id}/export?format=csv HTTP/1.1\r\nHost: x\r\nAuthorization: Bearer {VIEW}\r\n\r\n".encode())
    s.recv(65536)
    s.close()
    st, _, _, _ = request("GET", f"/api/runs/{run_id}/export?format=csv&channels=nope", token=VIEW)
    check(st == 422, f"export of an unknown channel → 422 before any row ({st})")
    check(request("GET", "/api/health")[0] == 200, "server healthy after an abandoned export")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--server", required=True)
    ap.add_argument("--repo", required=True)
    ap.add_argument("--stall-s", type=float, default=6.0)
    ap.add_argument("--levitate-s", type=float, default=12.0, help="recording time of the run to export")
    args = ap.parse_args()
    tmp = tempfile.mkdtemp(prefix="bc-server-stream-test-")
    spt.PORT = free = spt.free_port()
    with open(os.path.join(tmp, "server.json"), "w") as f:
        json.dump({"bind": "127.0.0.1", "port": free, "ws_send_queue_bytes": WS_QUEUE_BYTES,
                   "tokens": [{"name": "op", "role": "operator", "token": OP},
                              {"name": "viewer", "role": "viewer", "token": VIEW}]}, f)
    server = spt.Server(args.server, args.repo, tmp, free)
    server.start()
    try:
        request("POST", "/api/control/take", {}, token=OP)
        st, gs, _, _ = request("POST", "/api/designs", {"method": "lqr", "observer_factor": 4}, token=OP)
        check(st == 201, f"LQR design for the twin ({st})")
        run = slow_socket_check(server, gs["id"], args.stall_s)
        # a longer recording for the export
        run_id = lift(gs["id"])
        time.sleep(args.levitate_s)
        run = land_and_wait(run_id)
        if run["sample_count"] < 100000:
            # the supervisor tripped this lift-up early (overruns on a loaded machine): export the
            # longest recording there is instead (the first one, from the slow-client phase)
            print(f"note: run {run_id} {run['status']} {run.get('status_detail')!r} with {run['sample_count']} samples")
            runs = request("GET", "/api/runs?kind=liftup&page_size=100", token=VIEW)[1]["runs"]
            run = request("GET", f"/api/runs/{max(runs, key=lambda r: r['sample_count'])['id']}", token=VIEW)[1]
        check(run["status"] in ("completed", "failed") and run["sample_count"] > 100000,
              f"long run recorded: run {run['id']} ({run['sample_count']} samples × {len(run['channels'])} channels)")
        if run["sample_count"] >= 1500:
            csv_export_check(server, run)
        check(server.stop() == 0, "SIGTERM: clean exit")
    finally:
        if server.proc.poll() is None:
            server.proc.kill()
    if spt.failures:
        print(f"{len(spt.failures)} failures; server log in {tmp}")
        return 1
    shutil.rmtree(tmp, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
