#!/usr/bin/env python3
"""bc-server benchmark: REST latency under load while streaming, and WebSocket fan-out vs loop overruns.

Starts bc-server (temp db, config tokens) on a free port, designs an LQR gain set, lifts the twin, then
  phase A (no stream clients)   : --phase-s seconds, loop overruns counted
  phase B (20 dashboard clients at 1 kHz + 1 client at 20 kHz, all reading): same duration, overruns counted,
          and wrk -t1 -c8 --latency on GET /api/rig/state at the same time
and prints p50/p99 latency, frames received/dropped per client class, overruns A vs B.
usage: server_bench.py --server build/release/server/bc-server --repo . [--phase-s 10]
"""
import argparse, json, os, re, shutil, signal, socket, subprocess, sys, tempfile, threading, time
os.environ.setdefault("BC_RIG_CLOCK", "wall")  # the loop on its 50 µs wall clock (overruns are the point)
sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "..", "integration", "server"))
import server_process_test as t  # noqa: E402  (reuses its HTTP and WebSocket helpers)


def reader(sock, stats, stop):
    sock.settimeout(1.0)
    while not stop.is_set():
        try:
            op, data = t.ws_recv(sock)
        except (socket.timeout, TimeoutError):
            continue
        except (ConnectionError, OSError):
            return
        if op == 2:
            stats["frames"] += 1
            stats["bytes"] += len(data)
        elif op == 1 and json.loads(data).get("op") == "dropped":
            stats["dropped_notices"] += 1


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--server", required=True)
    ap.add_argument("--repo", required=True)
    ap.add_argument("--phase-s", type=float, default=10.0)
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
        print("liftup:", st, lift)
        time.sleep(1.5)
        s0 = t.request("GET", "/api/rig/state", token=t.VIEW)[1]
        time.sleep(a.phase_s)
        s1 = t.request("GET", "/api/rig/state", token=t.VIEW)[1]
        stop = threading.Event()
        clients = []
        for i in range(21):
            sock, st, _ = t.ws_connect("/api/stream", ["bc.stream.v1", "bearer." + t.VIEW])
            t.ws_recv(sock)
            rate = 20000 if i == 0 else 1000
            t.ws_send_text(sock, json.dumps({"op": "subscribe", "channels": "all" if i == 0 else ["x_d_m", "y_d_m", "x_nd_m", "y_nd_m"], "rate_hz": rate}))
            stats = {"frames": 0, "bytes": 0, "dropped_notices": 0, "rate": rate}
            th = threading.Thread(target=reader, args=(sock, stats, stop), daemon=True)
            th.start()
            clients.append((sock, stats, th))
        wrk = subprocess.run(["wrk", "-t1", "-c8", f"-d{int(a.phase_s)}s", "--latency",
                              "-H", "Authorization: Bearer " + t.VIEW, f"http://127.0.0.1:{t.PORT}/api/rig/state"],
                             capture_output=True, text=True)
        s2 = t.request("GET", "/api/rig/state", token=t.VIEW)[1]
        stop.set()
        for sock, _, _ in clients:
            sock.close()
        print(wrk.stdout)
        lat = dict(re.findall(r"^\s+(50|99)%\s+(\S+)", wrk.stdout, re.M))
        full = clients[0][1]
        dash = [c[1] for c in clients[1:]]
        result = {
            "state": s2["state"], "last_trip": s2.get("last_trip"), "rig_clock": s2.get("rig_clock"),
            "late_wakeups_without_clients": s1["counters"]["late_wakeups"] - s0["counters"]["late_wakeups"],
            "late_wakeups_with_clients": s2["counters"]["late_wakeups"] - s1["counters"]["late_wakeups"],
            "phase_s": a.phase_s,
            "overruns_without_clients": s1["counters"]["overruns"] - s0["counters"]["overruns"],
            "overruns_with_clients": s2["counters"]["overruns"] - s1["counters"]["overruns"],
            "dropped_telemetry_with_clients": s2["counters"]["dropped_telemetry"] - s1["counters"]["dropped_telemetry"],
            "rest_p50": lat.get("50"), "rest_p99": lat.get("99"),
            "full_rate_client": full,
            "dashboard_frames_min": min(d["frames"] for d in dash),
            "dashboard_frames_max": max(d["frames"] for d in dash),
        }
        print(json.dumps(result, indent=1))
        t.request("POST", "/api/rig/land", {}, token=t.OP)
        time.sleep(1.0)
    finally:
        srv.stop()
        shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
