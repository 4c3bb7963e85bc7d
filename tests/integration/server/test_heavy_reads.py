#!/usr/bin/env python3
"""Heavy and malformed reads against the real bc-server (twin, virtual rig clock), on a recording
of ≈ 25 s of loop time (≈ 500 000 samples × 26 channels).

1. Contract: a repeated channel in /samples, the CSV export and the .mat export is refused with a
   4xx problem+json before the first byte of a body; WebSocket handshake errors (no key, version 8,
   an over-long key) are RFC 9457 problem+json.
2. Load: 8 clients run the heaviest reads the API allows (/samples with max_points=100000 over the
   whole run and every channel, the .mat export of 500 000 samples, the whole CSV export, 1000-row
   pages of runs and events) in a loop. Meanwhile trips are sent (trip → reset, repeated): every
   trip must reach the loop while heavy reads are in flight (answered long before a heavy read
   finishes), /api/health must answer, and the server's anonymous memory must stay bounded.
   The trip's time to reach the loop is the server's CLOCK_MONOTONIC at the loop's acknowledgement
   (`acknowledged_monotonic_ns` of the answer) minus the client's before sending, on the same host;
   p50/p99/max are printed (the figure in docs/server.md comes from this test).
Python standard library only."""
import http.client
import json
import os
import socket
import sys
import threading
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import test_process as sp  # noqa: E402  (Server, request, check, ws_connect)

OP, VIEW = sp.OP, sp.VIEW
check = sp.check
HEAVY_CLIENTS = 8
TRIPS = 200


def req(method, path, body=None, token=OP):
    return sp.request(method, path, body, token=token)


state = sp.rig_state
wait_state = sp.wait_state


def rss_anon(pid):
    with open(f"/proc/{pid}/status") as f:
        for line in f:
            if line.startswith("RssAnon:"):
                return int(line.split()[1]) * 1024
    return 0


def record(seconds_loop_time):
    """A lift-up recording of the given loop time; returns the closed run."""
    req("POST", "/api/control/take", {})
    st, gs, _, _ = req("POST", "/api/designs", {"method": "lqr", "m_n": 25e-6, "u_max_a": 2.0,
                                                "integral_weight": 1e6, "observer_factor": 4})
    check(st == 201, "LQR designed")
    st, lift, _, _ = req("POST", "/api/rig/liftup", {"gainset_id": gs["id"], "profile": "ramp", "ramp_s": 0.2})
    check(st == 202, f"lift-up ({st})")
    s = wait_state({"levitating", "tripped"})
    check(s["state"] == "levitating", f"levitating ({s['state']})")
    start = s["time_s"]
    deadline = time.time() + 300
    while time.time() < deadline and state()["time_s"] < start + seconds_loop_time:
        time.sleep(0.2)
    req("POST", "/api/rig/land", {})
    wait_state({"landed"})
    deadline = time.time() + 60
    run = None
    while time.time() < deadline:
        run = req("GET", f"/api/runs/{lift['run_id']}", token=VIEW)[1]
        if run["status"] != "running":
            break
        time.sleep(0.2)
    return run


def raw_get(path, token=VIEW):
    """(status, headers text, first body bytes) of a GET, reading at most 64 KiB of the body."""
    s = socket.create_connection(("127.0.0.1", sp.PORT), timeout=60)
    s.sendall(f"GET {path} HTTP/1.1\r\nHost: x\r\nAuthorization: Bearer {token}\r\nConnection: close\r\n\r\n".encode())
    data = b""
    while b"\r\n\r\n" not in data:
        chunk = s.recv(65536)
        if not chunk:
            break
        data += chunk
    head, _, body = data.partition(b"\r\n\r\n")
    while len(body) < 65536:
        chunk = s.recv(65536)
        if not chunk:
            break
        body += chunk
    s.close()
    status = int(head.split(b" ")[1]) if head else 0
    return status, head.decode(errors="replace"), body


def contract_checks(run_id):
    for path in (f"/api/runs/{run_id}/samples?channels=x_d_m,x_d_m",
                 f"/api/runs/{run_id}/export?format=csv&channels=x_d_m,y_d_m,x_d_m",
                 f"/api/runs/{run_id}/export?format=mat&channels=x_d_m,x_d_m&from=0&to=1"):
        st, head, body = raw_get(path)
        problem = None
        try:
            problem = json.loads(body)
        except ValueError:
            pass
        check(400 <= st < 500 and "application/problem+json" in head and problem and problem.get("field") == "channels"
              and "x_d_m" in problem.get("detail", ""),
              f"repeated channel refused before any body: {path.split('?')[0].rsplit('/', 1)[1]} → {st} "
              f"{(problem or {}).get('detail', body[:80])}")
    # WebSocket handshakes Beast would refuse in plain text.
    base = ["GET /api/stream HTTP/1.1", f"Host: 127.0.0.1:{sp.PORT}", "Upgrade: websocket", "Connection: Upgrade",
            f"Sec-WebSocket-Protocol: bc.stream.v1, bearer.{VIEW}"]
    cases = {"no key": base + ["Sec-WebSocket-Version: 13"],
             "version 8": base + ["Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==", "Sec-WebSocket-Version: 8"],
             "over-long key": base + ["Sec-WebSocket-Key: " + "A" * 300, "Sec-WebSocket-Version: 13"]}
    for name, lines in cases.items():
        s = socket.create_connection(("127.0.0.1", sp.PORT), timeout=10)
        s.sendall(("\r\n".join(lines) + "\r\n\r\n").encode())
        data = b""
        while True:
            chunk = s.recv(65536)
            if not chunk:
                break
            data += chunk
            head, _, body = data.partition(b"\r\n\r\n")
            if b"content-length:" in head.lower():
                n = int(head.lower().split(b"content-length:")[1].split(b"\r\n")[0])
                if len(body) >= n:
                    break
        s.close()
        head, _, body = data.partition(b"\r\n\r\n")
        st = int(head.split(b" ")[1]) if head else 0
        problem = None
        try:
            problem = json.loads(body)
        except ValueError:
            pass
        check(400 <= st < 500 and b"application/problem+json" in head.lower() and problem and problem.get("status") == st,
              f"WebSocket handshake with {name}: problem+json ({st} {body[:80]!r})")
        if name == "version 8":
            check(b"sec-websocket-version: 13" in head.lower(), "version refusal names the version served (13)")


class HeavyClient(threading.Thread):
    """Runs the heaviest reads in a loop until stopped; records each read's [start, end]."""

    def __init__(self, run_id, index, stop):
        super().__init__(daemon=True)
        self.paths = [f"/api/runs/{run_id}/samples?max_points=100000",
                      f"/api/runs/{run_id}/export?format=mat&from=0&to=24.9",
                      f"/api/runs/{run_id}/export?format=csv",
                      "/api/runs?page_size=1000",
                      "/api/events?page_size=1000"]
        self.index, self.stop, self.spans, self.errors = index, stop, [], []

    def run(self):
        k = self.index
        while not self.stop.is_set():
            path = self.paths[k % len(self.paths)]
            k += 1
            t0 = time.monotonic()
            try:
                conn = http.client.HTTPConnection("127.0.0.1", sp.PORT, timeout=120)
                conn.request("GET", path, headers={"Authorization": "Bearer " + VIEW})
                res = conn.getresponse()
                while res.read(1 << 20):
                    pass
                conn.close()
                if res.status not in (200, 503):
                    self.errors.append(f"{path}: {res.status}")
            except (OSError, http.client.HTTPException) as e:  # e.g. a body cut short
                self.errors.append(f"{path}: {type(e).__name__} {e}")
            self.spans.append((t0, time.monotonic(), path))


def trips_under_load(server, run_id):
    stop = threading.Event()
    clients = [HeavyClient(run_id, i, stop) for i in range(HEAVY_CLIENTS)]
    rss0 = rss_anon(server.proc.pid)
    peak = [rss0]

    def sample_rss():
        while not stop.is_set():
            peak[0] = max(peak[0], rss_anon(server.proc.pid))
            time.sleep(0.02)

    sampler = threading.Thread(target=sample_rss, daemon=True)
    for c in clients:
        c.start()
    sampler.start()
    time.sleep(2.0)  # every client is inside a heavy read
    reach_ms, rtt_ms, health_ms, missing = [], [], [], 0
    trip_times = []
    for i in range(TRIPS):
        t0 = time.monotonic_ns()
        st, p, _, _ = req("POST", "/api/rig/trip", {"reason": f"latency {i}"})
        t1 = time.monotonic_ns()
        if st != 200:
            missing += 1
            continue
        trip_times.append((t0 / 1e9, t1 / 1e9))
        rtt_ms.append((t1 - t0) / 1e6)
        if "acknowledged_monotonic_ns" in p:
            reach_ms.append((p["acknowledged_monotonic_ns"] - t0) / 1e6)
        req("POST", "/api/rig/reset", {})
        if i % 20 == 0:
            h0 = time.monotonic()
            req("GET", "/api/health")
            health_ms.append((time.monotonic() - h0) * 1e3)
        time.sleep(0.02)
    stop.set()
    for c in clients:
        c.join(timeout=180)
    heavy = [end - start for c in clients for start, end, path in c.spans if "page_size" not in path]
    errors = [e for c in clients for e in c.errors]
    heavy.sort()
    rtt_ms.sort()
    reach_ms.sort()

    def pct(xs, q):
        return xs[min(len(xs) - 1, int(q * len(xs)))] if xs else float("nan")

    print(f"     load average {os.getloadavg()[0]:.1f}; {len(heavy)} heavy reads (median {pct(heavy, 0.5):.2f} s, "
          f"max {pct(heavy, 1.0):.2f} s); trips: reach the loop p50 {pct(reach_ms, 0.5):.2f} ms, "
          f"p99 {pct(reach_ms, 0.99):.2f} ms, max {pct(reach_ms, 1.0):.2f} ms; round trip p50 {pct(rtt_ms, 0.5):.2f} ms, "
          f"p99 {pct(rtt_ms, 0.99):.2f} ms; health max {max(health_ms or [0]):.1f} ms; "
          f"RssAnon {rss0 / 2**20:.0f} → peak {peak[0] / 2**20:.0f} MiB")
    check(missing == 0, f"every trip accepted ({missing} not)")
    check(not errors, f"every heavy read answered in full, 200 (or 503 when the server is busy) ({len(errors)}: {errors[:3]})")
    # Every trip was sent while heavy reads were running (a span that began before and ended after).
    overlapped = sum(any(s <= t0 and e >= t1 for c in clients for s, e, _ in c.spans) for t0, t1 in trip_times)
    check(overlapped >= len(trip_times) * 0.9, f"trips were measured while heavy reads ran ({overlapped}/{len(trip_times)})")
    check(len(reach_ms) == len(trip_times), "every trip answer carries acknowledged_monotonic_ns")
    # Not behind the heavy reads: a trip waiting for an I/O thread would take the rest of a heavy
    # read (median ≈ seconds); the bound is a tenth of the fastest heavy read.
    check(heavy and pct(reach_ms, 0.99) < 0.1 * heavy[0] * 1e3,
          f"trips do not wait behind heavy reads (p99 {pct(reach_ms, 0.99):.1f} ms vs fastest heavy read "
          f"{heavy[0] * 1e3 if heavy else 0:.0f} ms)")
    check(max(health_ms or [0]) < 0.1 * (heavy[0] * 1e3 if heavy else 0), "health answers during the load")
    check(peak[0] - rss0 < 400 * 2**20, f"anonymous memory bounded ({(peak[0] - rss0) / 2**20:.0f} MiB over baseline)")


def checks(server, tmp):
    server.start()
    run = record(25.5)
    check(run and run["status"] == "completed" and run["sample_count"] >= 500_000,
          f"recording of ≥ 500 000 samples ({run and run['sample_count']})")
    if run:
        contract_checks(run["id"])
        trips_under_load(server, run["id"])
    check(server.stop() == 0, "SIGTERM: clean exit")


def main():
    return sp.run_server_test(sp.parse_server_args(), "bc-heavy-reads-", checks)


if __name__ == "__main__":
    sys.exit(main())
