#!/usr/bin/env python3
"""bc-server benchmark: REST latency under load while streaming, and WebSocket fan-out vs loop overruns.

Starts bc-server (temp db, config tokens, the loop on its 50 µs wall clock unless BC_RIG_CLOCK says
otherwise), designs an LQR gain set, lifts the twin, then alternates --rounds times
  phase A (no stream clients)   : --phase-s seconds; loop overruns and late wake-ups counted;
                                  wrk on GET /api/rig/state (REST baseline, no streaming)
  phase B (20 dashboard clients, 4 channels at 1 kHz, + 1 client with all channels at 20 kHz, all
          reading in threads)   : same duration and counters, wrk at the same time
A and B alternate (A B A B ...) so a change in the machine's background load hits both alike; the
load average is recorded per phase. Per client: frames, samples, sequence gaps, drop notices.
usage: bench_server.py --server build/release/server/bc-server --repo . [--phase-s 5] [--rounds 2]
"""
import argparse, json, os, re, shutil, socket, struct, subprocess, sys, tempfile, threading, time
os.environ.setdefault("BC_RIG_CLOCK", "wall")  # the loop on its 50 µs wall clock (overruns are the point)
sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "..", "integration", "server"))
import test_process as t  # noqa: E402  (reuses its HTTP and WebSocket helpers)


def reader(sock, stats, stop):
    sock.settimeout(1.0)
    last_seq = None
    while not stop.is_set():
        try:
            op, data = t.ws_recv(sock)
        except (socket.timeout, TimeoutError):
            continue
        except (ConnectionError, OSError):
            return
        if op == 2:
            _, _, _, m, _, _, seq = struct.unpack_from("<BBHIQII", data, 0)
            if last_seq is not None and seq != last_seq + 1:
                stats["gaps"] += 1
            last_seq = seq
            stats["frames"] += 1
            stats["samples"] += m
            stats["bytes"] += len(data)
        elif op == 1 and json.loads(data).get("op") == "dropped":
            stats["dropped_notices"] += 1


def loadavg():
    with open("/proc/loadavg") as f:
        return float(f.read().split()[0])


def run_wrk(seconds, port):
    out = subprocess.run(["wrk", "-t1", "-c8", f"-d{int(seconds)}s", "--latency",
                          "-H", "Authorization: Bearer " + t.VIEW, f"http://127.0.0.1:{port}/api/rig/state"],
                         capture_output=True, text=True).stdout
    lat = dict(re.findall(r"^\s+(50|99)%\s+(\S+)", out, re.M))
    rps = re.search(r"Requests/sec:\s+(\S+)", out)
    return {"p50": lat.get("50"), "p99": lat.get("99"), "req_per_s": float(rps.group(1)) if rps else None}


def counters():
    return t.request("GET", "/api/rig/state", token=t.VIEW)[1]


def phase(kind, seconds):
    """One phase; kind 'A' (no clients) or 'B' (21 clients). Returns its measurements."""
    stop = threading.Event()
    clients = []
    if kind == "B":
        for i in range(21):
            sock, _, _ = t.ws_connect("/api/stream", ["bc.stream.v1", "bearer." + t.VIEW])
            t.ws_recv(sock)
            rate = 20000 if i == 0 else 1000
            t.ws_send_text(sock, json.dumps({"op": "subscribe",
                                             "channels": "all" if i == 0 else ["x_d_m", "y_d_m", "x_nd_m", "y_nd_m"],
                                             "rate_hz": rate}))
            stats = {"frames": 0, "samples": 0, "bytes": 0, "gaps": 0, "dropped_notices": 0, "rate": rate}
            th = threading.Thread(target=reader, args=(sock, stats, stop), daemon=True)
            th.start()
            clients.append((sock, stats, th))
        time.sleep(0.5)  # subscriptions answered, streams flowing
    s0 = counters()
    load0 = loadavg()
    rest = run_wrk(seconds, t.PORT)
    s1 = counters()
    stop.set()
    for sock, _, th in clients:
        sock.close()
    for _, _, th in clients:
        th.join(timeout=3)
    c0, c1 = s0["counters"], s1["counters"]
    out = {"phase": kind, "load_avg_1min": round((load0 + loadavg()) / 2, 2), "state": s1["state"],
           "cycles": c1["cycles"] - c0["cycles"], "overruns": c1["overruns"] - c0["overruns"],
           "late_wakeups": c1["late_wakeups"] - c0["late_wakeups"],
           "dropped_telemetry": c1["dropped_telemetry"] - c0["dropped_telemetry"], "rest": rest}
    if clients:
        full, dash = clients[0][1], [c[1] for c in clients[1:]]
        out["full_rate_client"] = full
        out["dashboard_frames_min_max"] = [min(d["frames"] for d in dash), max(d["frames"] for d in dash)]
        out["dashboard_gaps"] = sum(d["gaps"] for d in dash)
        out["dashboard_drop_notices"] = sum(d["dropped_notices"] for d in dash)
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--server", required=True)
    ap.add_argument("--repo", required=True)
    ap.add_argument("--phase-s", type=float, default=5.0)
    ap.add_argument("--rounds", type=int, default=2)
    a = ap.parse_args()
    tmp = tempfile.mkdtemp(prefix="bc-bench-")
    t.PORT = t.free_port()
    with open(os.path.join(tmp, "server.json"), "w") as f:
        json.dump({"port": t.PORT, "tokens": [{"name": "op", "role": "operator", "token": t.OP},
                                              {"name": "viewer", "role": "viewer", "token": t.VIEW}]}, f)
    srv = t.Server(a.server, a.repo, tmp, t.PORT)
    srv.start()
    try:
        t.request("POST", "/api/control/take", {}, token=t.OP)
        st, gs, _, _ = t.request("POST", "/api/designs", {"method": "lqr", "observer_factor": 4}, token=t.OP)
        assert st == 201, gs
        st, lift, _, _ = t.request("POST", "/api/rig/liftup", {"gainset_id": gs["id"]}, token=t.OP)
        print("liftup:", st, lift, file=sys.stderr)
        time.sleep(1.5)
        phases = []
        for _ in range(a.rounds):
            for kind in "AB":
                phases.append(phase(kind, a.phase_s))
                print(json.dumps(phases[-1]), file=sys.stderr)
        total = {k: {"overruns": sum(p["overruns"] for p in phases if p["phase"] == k),
                     "late_wakeups": sum(p["late_wakeups"] for p in phases if p["phase"] == k),
                     "cycles": sum(p["cycles"] for p in phases if p["phase"] == k),
                     "dropped_telemetry": sum(p["dropped_telemetry"] for p in phases if p["phase"] == k)}
                 for k in "AB"}
        final = counters()
        print(json.dumps({"rig_clock": os.environ["BC_RIG_CLOCK"], "phase_s": a.phase_s, "rounds": a.rounds,
                          "final_state": final["state"], "last_trip": final.get("last_trip"),
                          "totals_without_clients_A": total["A"], "totals_with_clients_B": total["B"],
                          "phases": phases}, indent=1))
        t.request("POST", "/api/rig/land", {}, token=t.OP)
        time.sleep(1.0)
    finally:
        srv.stop()
        shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
