#!/usr/bin/env python3
"""Runs bc-server as a real process on a free loopback port with a temporary database and
config tokens, and checks the REST API, auth, errors, the WebSocket stream, restart after kill -9
and the commissioning script (steps the build supports)."""
import argparse
import base64
import http.client
import json
import os
import shutil
import signal
import socket
import struct
import subprocess
import sys
import tempfile
import time

OP, OP2, VIEW = "operator-token-0123456789", "operator2-token-0123456789", "viewer-token-0123456789"
failures = []


def check(cond, what):
    print(("ok   " if cond else "FAIL ") + what)
    if not cond:
        failures.append(what)


def wait_until(pred, timeout_s, interval_s=0.05):
    """pred()'s first truthy value within timeout_s seconds, else None."""
    deadline = time.time() + timeout_s
    while time.time() < deadline:
        value = pred()
        if value:
            return value
        time.sleep(interval_s)
    return None


def free_port():
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    return port


class Server:
    def __init__(self, binary, repo, tmp, port, config_dir=None):
        self.binary, self.repo, self.tmp, self.port = binary, repo, tmp, port
        self.config_dir = config_dir or os.path.join(repo, "config")
        self.proc = None
        self.extra_args = []  # e.g. ["--rig", "ethercat:ecm"]

    def start(self):
        log = open(os.path.join(self.tmp, "server.log"), "a")
        self.proc = subprocess.Popen(
            [self.binary, "--server-config", os.path.join(self.tmp, "server.json"),
             "--config", self.config_dir, "--port", str(self.port),
             "--db", os.path.join(self.tmp, "bc.sqlite"), "--web", os.path.join(self.repo, "web"),
             "--rig-clock", os.environ.get("BC_RIG_CLOCK", "virtual")] + self.extra_args,
            stdout=log, stderr=subprocess.STDOUT, cwd=self.repo)
        for _ in range(300):
            try:
                if request("GET", "/api/health", port=self.port)[0] == 200:
                    return
            except OSError:
                pass
            if self.proc.poll() is not None:
                raise RuntimeError("bc-server exited: see " + os.path.join(self.tmp, "server.log"))
            time.sleep(0.1)
        raise RuntimeError("bc-server did not become healthy")

    def stop(self, sig=signal.SIGTERM):
        self.proc.send_signal(sig)
        return self.proc.wait(timeout=30)


PORT = 0


def skip(reason):
    """Exit status of a test this machine cannot run: 77 (CTest's skip, SKIP_RETURN_CODE), or 1
    under BC_REQUIRE_ALL_TESTS=1 (.ci/run), where a skip would hide lost coverage."""
    if os.environ.get("BC_REQUIRE_ALL_TESTS") == "1":
        print(f"FAIL: cannot run here, and BC_REQUIRE_ALL_TESTS=1 forbids skipping: {reason}")
        return 1
    print(f"skipped: {reason}")
    return 77


def parse_server_args():
    ap = argparse.ArgumentParser()
    ap.add_argument("--server", required=True)
    ap.add_argument("--repo", required=True)
    return ap.parse_args()


def configured_server(args, tmp, control_lease_s=60, config_dir=None):
    """A Server (not started) on a free loopback port, with the test's operator and viewer tokens in
    tmp/server.json (and the configuration directory `config_dir`, default the repository's);
    sets PORT for request()."""
    global PORT
    PORT = free_port()
    with open(os.path.join(tmp, "server.json"), "w") as f:
        json.dump({"bind": "127.0.0.1", "port": PORT, "control_lease_s": control_lease_s,
                   "tokens": [{"name": "op", "role": "operator", "token": OP},
                              {"name": "viewer", "role": "viewer", "token": VIEW}]}, f)
    return Server(args.server, args.repo, tmp, PORT, config_dir)


def fault_row(repo, fault):
    """The cells of one row of the fault matrix in docs/faults.md, by state ({"landed": ..., ...})."""
    with open(os.path.join(repo, "docs", "faults.md")) as f:
        lines = f.read().split("## The matrix", 1)[1].splitlines()
    table = [[c.strip() for c in line.strip().strip("|").split("|")] for line in lines if line.startswith("|")]
    for cells in table[2:]:
        if cells[0] == fault:
            return dict(zip(table[0][1:], cells[1:]))
    return None


def rig_state():
    return request("GET", "/api/rig/state", token=VIEW)[1]


def wait_state(want, timeout_s=60.0):
    """Polls /api/rig/state until its state is in `want` (a set); returns the last state read."""
    deadline = time.time() + timeout_s
    s = None
    while time.time() < deadline:
        s = rig_state()
        if s["state"] in want:
            return s
        time.sleep(0.05)
    return s


def wait_run(run_id, timeout_s=60.0):
    """Polls the run until it is no longer running; returns the last record read."""
    deadline = time.time() + timeout_s
    run = None
    while time.time() < deadline:
        run = request("GET", f"/api/runs/{run_id}", token=VIEW)[1]
        if run["status"] != "running":
            return run
        time.sleep(0.1)
    return run


def run_server_test(args, prefix, body):
    """Runs body(server, tmp) against a configured server (not started) in a new temporary folder,
    kills the server if body left it running, keeps the folder when a check failed; the exit status."""
    tmp = tempfile.mkdtemp(prefix=prefix)
    server = configured_server(args, tmp)
    try:
        body(server, tmp)
    finally:
        if server.proc and server.proc.poll() is None:
            server.proc.kill()
            server.proc.wait()
        if failures:
            print(f"logs kept in {tmp}")
        else:
            shutil.rmtree(tmp, ignore_errors=True)
    if failures:
        print(f"{len(failures)} failures")
        return 1
    return 0


def request(method, path, body=None, token=None, headers=None, port=None, raw=None):
    conn = http.client.HTTPConnection("127.0.0.1", port or PORT, timeout=60)
    h = dict(headers or {})
    if token:
        h["Authorization"] = "Bearer " + token
    data = raw
    if body is not None:
        data = json.dumps(body).encode()
        h.setdefault("Content-Type", "application/json")
    conn.request(method, path, body=data, headers=h)
    res = conn.getresponse()
    text = res.read()
    ctype = res.getheader("Content-Type", "")
    conn.close()
    parsed = None
    if "json" in ctype and text:
        parsed = json.loads(text)
    return res.status, parsed, ctype, text


LEFTOVER = {}


def ws_connect(path, protocols=None, origin=None):
    s = socket.create_connection(("127.0.0.1", PORT), timeout=10)
    key = base64.b64encode(os.urandom(16)).decode()
    lines = [f"GET {path} HTTP/1.1", f"Host: 127.0.0.1:{PORT}", "Upgrade: websocket",
             "Connection: Upgrade", f"Sec-WebSocket-Key: {key}", "Sec-WebSocket-Version: 13"]
    if protocols:
        lines.append("Sec-WebSocket-Protocol: " + ", ".join(protocols))
    if origin:
        lines.append("Origin: " + origin)
    s.sendall(("\r\n".join(lines) + "\r\n\r\n").encode())
    head = b""
    while b"\r\n\r\n" not in head:
        chunk = s.recv(4096)
        if not chunk:
            break
        head += chunk
    status = int(head.split(b" ")[1])
    end = head.index(b"\r\n\r\n") + 4
    LEFTOVER[s.fileno()] = head[end:]  # the first frame may arrive with the handshake
    return s, status, head[:end].decode(errors="replace")


def ws_send_text(s, text):
    payload = text.encode()
    mask = os.urandom(4)
    header = bytes([0x81])
    n = len(payload)
    header += bytes([0x80 | n]) if n < 126 else bytes([0x80 | 126]) + struct.pack(">H", n)
    s.sendall(header + mask + bytes(b ^ mask[i % 4] for i, b in enumerate(payload)))


def ws_recv(s):
    """One whole WebSocket message: (opcode, payload); continuation frames are joined and
    control frames between them skipped (a close frame raises ConnectionError)."""
    def exact(n):
        pending = LEFTOVER.get(s.fileno(), b"")
        buf, LEFTOVER[s.fileno()] = pending[:n], pending[n:]
        while len(buf) < n:
            chunk = s.recv(n - len(buf))
            if not chunk:
                raise ConnectionError("closed")
            buf += chunk
        return buf
    opcode, payload = None, b""
    while True:
        b0, b1 = exact(2)
        n = b1 & 0x7F
        if n == 126:
            n = struct.unpack(">H", exact(2))[0]
        elif n == 127:
            n = struct.unpack(">Q", exact(8))[0]
        data = exact(n)
        op = b0 & 0x0F
        if op >= 8:
            if op == 8:
                raise ConnectionError("closed by server")
            continue
        if op != 0:
            opcode = op
        payload += data
        if b0 & 0x80:
            return opcode, payload


def main():
    global PORT
    ap = argparse.ArgumentParser()
    ap.add_argument("--server", required=True)
    ap.add_argument("--repo", required=True)
    args = ap.parse_args()
    tmp = tempfile.mkdtemp(prefix="bc-server-test-")
    PORT = free_port()
    with open(os.path.join(tmp, "server.json"), "w") as f:
        json.dump({"bind": "127.0.0.1", "port": PORT, "control_lease_s": 30,
                   "tokens": [{"name": "op", "role": "operator", "token": OP},
                              {"name": "op2", "role": "operator", "token": OP2},
                              {"name": "viewer", "role": "viewer", "token": VIEW}]}, f)
    server = Server(args.server, args.repo, tmp, PORT)
    server.start()
    try:
        run_checks(args)
        # crash: kill -9 during a recording, restart, the run is aborted and its committed data readable
        run_id = liftup_for_crash()
        before = request("GET", "/api/gainsets", token=VIEW)[1]
        server.stop(signal.SIGKILL)
        server.start()
        after = request("GET", "/api/gainsets", token=VIEW)[1]
        check(before == after and len(after["gainsets"]) >= 1, "after kill -9 and restart every gain set is intact")
        if run_id:
            st, run, _, _ = request("GET", f"/api/runs/{run_id}", token=VIEW)
            check(st == 200 and run["status"] == "aborted", f"interrupted recording marked aborted ({run.get('status')})")
            check(run["sample_count"] >= 2000, f"committed chunks survived the crash ({run['sample_count']} samples)")
            st, smp, _, _ = request("GET", f"/api/runs/{run_id}/samples?channels=y_d_m&max_points=2000", token=VIEW)
            check(st == 200 and smp["samples_in_range"] == run["sample_count"], "aborted run's samples readable")
        check(server.stop() == 0, "SIGTERM: clean exit code 0")
    finally:
        if server.proc.poll() is None:
            server.proc.kill()
    if failures:
        print(f"{len(failures)} failures; server log in {tmp}")
        return 1
    shutil.rmtree(tmp, ignore_errors=True)
    return 0


def run_checks(args):
    st, body, ctype, _ = request("GET", "/api/health")
    check(st == 200 and body["status"] == "ok", "health without token")
    st, body, ctype, _ = request("GET", "/api/model")
    check(st == 401 and ctype.startswith("application/problem+json"), "401 problem without token")
    st, body, _, _ = request("GET", "/api/model", token="wrong")
    check(st == 401, "401 with unknown token")
    st, spec, _, _ = request("GET", "/api/openapi.json")
    check(st == 200 and spec["openapi"].startswith("3."), "openapi document")
    for p in ["/api/health", "/api/model", "/api/designs", "/api/gainsets/{id}/activate", "/api/runs/{id}/samples",
              "/api/rig/liftup", "/api/stream", "/api/control/take", "/api/storage", "/api/runs/{id}/pin"]:
        check(p in spec["paths"], f"openapi lists {p}")
    st, who, _, _ = request("GET", "/api/whoami", token=VIEW)
    check(st == 200 and who["role"] == "viewer", "whoami viewer")
    st, model, _, _ = request("GET", "/api/model", token=VIEW)
    model_ok = st == 200
    check(model_ok, f"GET /api/model ({st})")
    if model_ok:
        unstable = sorted(p["re"] for p in model["open_loop_poles"] if p["re"] > 1)
        check(abs(unstable[-1] - 339.7) < 0.5, f"open-loop translation pole 339.7 rad/s (got {unstable[-1]:.2f})")
    lqr = {"method": "lqr", "m_n": 25e-6, "u_max_a": 2.0, "integral_weight": 1e6, "observer_factor": 10}
    st, _, _, _ = request("POST", "/api/designs", lqr, token=VIEW)
    check(st == 403, "viewer cannot design (403)")
    st, _, _, _ = request("POST", "/api/designs", lqr, token=OP)
    check(st == 409, "operator without control gets 409")
    st, c, _, _ = request("POST", "/api/control/take", {}, token=OP)
    check(st == 200 and c["holder"] == "op", "take control")
    st, _, _, _ = request("POST", "/api/control/take", {}, token=OP2)
    check(st == 409, "second operator take → 409")
    st, p, _, _ = request("POST", "/api/designs", dict(lqr, m_n=-1), token=OP)
    check(st == 422 and p.get("field") == "m_n", f"out-of-range m_n → 422 naming the field ({st} {p})")
    st, p, _, _ = request("POST", "/api/designs", dict(lqr, m_n="big"), token=OP)
    check(st == 400 and p.get("field") == "m_n", "wrong type → 400 naming the field")
    st, p, _, _ = request("POST", "/api/designs", {"u_max_a": 2}, token=OP)
    check(st == 400 and p.get("field") == "method", "missing method → 400")
    st, _, _, _ = request("POST", "/api/designs", raw=b"{}", token=OP, headers={"Content-Type": "text/plain"})
    check(st == 415, "non-JSON content type → 415")
    st, _, _, _ = request("POST", "/api/designs", raw=b"[" * 100 + b"]" * 100, token=OP, headers={"Content-Type": "application/json"})
    check(st == 400, "deeply nested JSON → 400")
    # declared 2 MiB body: refused from the header, before the body is read
    raw = socket.create_connection(("127.0.0.1", PORT), timeout=10)
    raw.sendall((f"POST /api/designs HTTP/1.1\r\nHost: x\r\nAuthorization: Bearer {OP}\r\n"
                 f"Content-Type: application/json\r\nContent-Length: {2 << 20}\r\n\r\n{{").encode())
    reply = raw.recv(4096).decode(errors="replace")
    raw.close()
    check(reply.startswith("HTTP/1.1 413") and "problem+json" in reply, "2 MiB body → 413 problem")
    st, _, _, _ = request("POST", "/api/designs", raw=b"{\"method\":", token=OP, headers={"Content-Type": "application/json"})
    check(st == 400, "malformed JSON → 400")
    n_before = len(request("GET", "/api/gainsets", token=VIEW)[1]["gainsets"])
    st, gs, _, _ = request("POST", "/api/designs", lqr, token=OP)
    check(st == 201 and gs["stable"] and len(gs["K"]) == 4 and len(gs["K"][0]) == 12, f"LQR design stored ({st})")
    st, pp, _, _ = request("POST", "/api/designs", {"method": "pole_placement"}, token=OP)
    check(st == 201 and pp["method"] == "pole_placement", f"pole placement (paper's 16-fold pole) stored ({st})")
    n_after = len(request("GET", "/api/gainsets", token=VIEW)[1]["gainsets"])
    check(n_after == n_before + 2, "bad requests stored nothing; two good ones stored two gain sets")
    if st == 201:
        st, g, _, _ = request("GET", f"/api/gainsets/{gs['id']}", token=VIEW)
        check(st == 200 and g["K_I"] and g["L"], "GET gain set with matrices")
    # Cursor paging, as /api/runs: pages of one walk every gain set once, newest first; unknown
    # parameters and foreign tokens are refused, not ignored.
    everything = request("GET", "/api/gainsets?page_size=1000", token=VIEW)[1]["gainsets"]
    walked, token, pages = [], "", 0
    while pages <= len(everything):
        st, page, _, _ = request("GET", "/api/gainsets?page_size=1" + (f"&page_token={token}" if token else ""), token=VIEW)
        if st != 200:
            break
        walked += [g["id"] for g in page["gainsets"]]
        pages += 1
        token = page["next_page_token"]
        if not token:
            break
    ids = [g["id"] for g in everything]
    check(len(ids) >= 2 and walked == ids and ids == sorted(ids, reverse=True) and pages == len(ids),
          f"gain sets page by cursor ({pages} pages of 1: {walked} vs {ids})")
    check(request("GET", "/api/gainsets?pagesize=1", token=VIEW)[0] == 400, "gain sets: unknown query parameter → 400")
    check(request("GET", "/api/gainsets?page_token=garbage", token=VIEW)[0] == 400, "gain sets: foreign page_token → 400")
    check(request("GET", "/api/gainsets?page_size=0", token=VIEW)[0] == 422, "gain sets: page_size 0 → 422")
    check(request("GET", "/api/gainsets/99999", token=VIEW)[0] == 404, "unknown gain set → 404")
    check(request("GET", "/api/gainsets/abc", token=VIEW)[0] == 404, "non-numeric id → 404")
    check(request("DELETE", "/api/model", token=OP)[0] == 405, "wrong method → 405")
    st, runs, _, _ = request("GET", "/api/runs?page_size=5", token=VIEW)
    check(st == 200 and "next_page_token" in runs, "list runs")
    check(request("GET", "/api/runs?kind=nonsense", token=VIEW)[0] == 422, "bad run kind → 422")
    check(request("GET", "/api/runs?page_size=0", token=VIEW)[0] == 422, "page_size 0 → 422")
    st, ev, _, _ = request("GET", "/api/events?page_size=50", token=VIEW)
    check(st == 200 and any(e["kind"] == "gain_set" and e["actor"] == "op" for e in ev["events"]), "events record actor")
    # The server runs the twin (rig "sim"): its state is always there, landed before any lift-up,
    # with the loop cycling (cycles grow between two reads).
    st, rs, _, _ = request("GET", "/api/rig/state", token=VIEW)
    time.sleep(0.2)
    st2, rs2, _, _ = request("GET", "/api/rig/state", token=VIEW)
    check(st == 200 and st2 == 200 and rs.get("rig") == "sim" and rs.get("state") == "landed" and
          rs.get("rig_clock") == os.environ.get("BC_RIG_CLOCK", "virtual") and
          rs2["counters"]["cycles"] > rs["counters"]["cycles"] > 0 and rs["counters"]["trips"] == 0,
          f"rig state of the twin: {st}/{st2}, rig {rs.get('rig')!r}, state {rs.get('state')!r}, clock "
          f"{rs.get('rig_clock')!r}, cycles {rs.get('counters', {}).get('cycles')} → {rs2.get('counters', {}).get('cycles')}")
    st, _, ctype, _ = request("GET", "/../../etc/passwd")
    check(st in (400, 404), "no path traversal")
    # PUT model: bad value names the key; good one makes a new version
    if model_ok:
        params = model["parameters"]
        bad = json.loads(json.dumps(params))
        bad["mass_kg"] = -3
        st, p, _, _ = request("PUT", "/api/model", bad, token=OP)
        check(st == 422 and "mass_kg" in (p.get("field", "") + p.get("detail", "")), f"PUT model with negative mass → 422 ({st})")
        st, m2, _, _ = request("PUT", "/api/model", params, token=OP)
        check(st == 201 and m2["version"] == model["version"] + 1, f"PUT model → new version ({st})")
    # WebSocket
    s, st, _ = ws_connect("/api/stream")
    check(st == 401, "WS without token → 401")
    s.close()
    s, st, _ = ws_connect("/api/stream", ["bc.stream.v1", "bearer." + VIEW], origin="http://evil.example")
    check(st == 403, "WS from a foreign Origin → 403")
    s.close()
    clients = []
    for i in range(3):
        s, st, head = ws_connect("/api/stream", ["bc.stream.v1", "bearer." + VIEW], origin=f"http://127.0.0.1:{PORT}")
        check(st == 101 and "bc.stream.v1" in head, f"WS client {i} upgraded with subprotocol")
        op, data = ws_recv(s)
        info = json.loads(data)
        check(op == 1 and info["op"] == "server_info" and len(info["channels"]) > 0, f"WS client {i} server_info")
        clients.append((s, info))
    s, info = clients[0]
    ws_send_text(s, json.dumps({"op": "subscribe", "channels": [info["channels"][1]["name"]], "rate_hz": 1000}))
    op, data = ws_recv(s)
    check(json.loads(data).get("op") == "subscribed" and json.loads(data)["decimation"] == 20, "WS subscribe at 1 kHz")
    ws_send_text(s, "{bad")
    # Telemetry of the 1 kHz subscription (binary) and broadcasts (state, events) may arrive before
    # the reply; the reply is the first text message whose op is "error".
    got_error = False
    for _ in range(1000):
        op, data = ws_recv(s)
        if op == 1 and json.loads(data).get("op") == "error":
            got_error = True
            break
    check(got_error, "WS bad message → error message, connection stays")
    s2, st, _ = ws_connect("/api/stream?token=" + VIEW)
    check(st == 101, "WS token as query parameter")
    s2.close()
    for s, _ in clients:
        s.close()
    # step IV directly: bad input, then a stored liftup_sim run with metrics
    st, p, _, _ = request("POST", "/api/simulations/liftup", {"gainset_id": gs["id"], "duration_s": 99}, token=OP)
    check(st == 422 and p.get("field") == "duration_s", "simulation duration out of range → 422")
    st, sim, _, _ = request("POST", "/api/simulations/liftup", {"gainset_id": gs["id"]}, token=OP)
    check(st == 201 and sim["passed"] and len(sim["traces"]["t_s"]) > 100, f"step IV simulated lift-up passes ({st})")
    if st == 201:
        req = sim["metrics"].get("requirements", {})
        rows = ["overshoot_m", "settling_time_s", "peak_current_a", "steady_rms_current_a", "final_error_m"]
        check(all(r in req and "limit" in req[r] and req[r]["source"] and len(req[r]["ends"]) == 2 for r in rows)
              and req["peak_current_a"]["source"].startswith("config/machine.json drive_current_limit_a")
              and abs(req["peak_current_a"]["limit"] - 1.01 * model["parameters"]["drive_current_limit_a"]["value"]) < 1e-9
              and all(req[r]["pass"] for r in rows) == sim["passed"],
              "step IV metrics.requirements: limit, source and verdict per metric (drive limit from machine.json)")
        st, run, _, _ = request("GET", f"/api/runs/{sim['run_id']}", token=VIEW)
        check(st == 200 and run["kind"] == "liftup_sim" and run["status"] == "completed" and run["sample_count"] > 1000,
              "simulation stored as a completed liftup_sim run")
        st, smp, _, _ = request("GET", f"/api/runs/{sim['run_id']}/samples?channels=y_d_m&max_points=100", token=VIEW)
        check(st == 200 and smp["decimated"] and len(smp["min"][0]) <= 100, "decimated samples of the run")
        # y_D starts on the backup bearing (about -C_min) and ends near the centre
        check(min(smp["min"][0]) < -200e-6 and abs(smp["max"][0][-1]) < 20e-6, "simulated y_D rises from the backup bearing to the centre")
        st, _, ctype, text = request("GET", f"/api/runs/{sim['run_id']}/export?format=csv&channels=y_d_m", token=VIEW)
        check(st == 200 and ctype.startswith("text/csv") and text.count(b"\n") > 1000, "CSV export")
        bad_input_sweep(gs["id"], sim["run_id"])
        pin_checks(sim["run_id"])
        delete_samples_checks(sim["run_id"])
    # the README script, every step, on the twin
    steps = "model,design,simulate,liftup,land"
    r = subprocess.run([sys.executable, os.path.join(args.repo, "server/scripts/commission_twin.py"),
                        "--url", f"http://127.0.0.1:{PORT}", "--token", OP, "--steps", steps],
                       capture_output=True, text=True, timeout=120)
    print(r.stdout + r.stderr)
    check(r.returncode == 0, f"commission_twin.py --steps {steps}")
    st, _, _, _ = request("POST", "/api/control/release", {}, token=OP)
    check(st == 200, "release control")


def storage_status():
    st, s, _, _ = request("GET", "/api/storage", token=VIEW)
    check(st == 200, f"GET /api/storage ({st})")
    return s


def pin_checks(run_id):
    """POST/DELETE /api/runs/{id}/pin on an ended run: refused requests change nothing; a pin shows on
    the run, in /api/storage and as a storage event; unpinning undoes it; both are idempotent."""
    health = request("GET", "/api/health")[1]["storage"]
    before, status = request("GET", f"/api/runs/{run_id}", token=VIEW)[1], storage_status()
    check(not before["pinned"] and before["samples"] == "full" and before["sample_bytes"] > 0
          and status["used_bytes"] >= before["sample_bytes"] and status["budget_bytes"] > 0
          and status["budget_source"] == "default" and health["budget_bytes"] == status["budget_bytes"]
          and health["used_bytes"] == status["used_bytes"],
          f"run, /api/storage and health show samples, use and the budget ({status})")
    for method, token, path, body, code, field in [
            ("POST", VIEW, f"/api/runs/{run_id}/pin", {}, 403, None),
            ("POST", OP, "/api/runs/99999/pin", {}, 404, None),
            ("POST", OP, f"/api/runs/{run_id}/pin", {"forever": True}, 400, "forever"),
            ("POST", OP, f"/api/runs/{run_id}/pin?forever=1", {}, 400, "forever"),
            ("DELETE", VIEW, f"/api/runs/{run_id}/pin", None, 403, None),
            ("GET", VIEW, "/api/storage?run=1", None, 400, "run")]:
        st, p, _, _ = request(method, path, body, token=token)
        check(st == code and (field is None or p["field"] == field), f"{method} {path} {body or ''}: {code} ({st})")
    check(not request("GET", f"/api/runs/{run_id}", token=VIEW)[1]["pinned"] and storage_status()["pinned_runs"] == 0,
          "refused pins changed nothing")
    for attempt in (1, 2):
        st, run, _, _ = request("POST", f"/api/runs/{run_id}/pin", {}, token=OP)
        check(st == 200 and run["pinned"], f"pin ({attempt}): 200, pinned ({st})")
    s = storage_status()
    check(s["pinned_runs"] == 1 and s["pinned_bytes"] == before["sample_bytes"], f"/api/storage counts the pin ({s})")
    events = request("GET", f"/api/events?kind=storage&run_id={run_id}", token=VIEW)[1]["events"]
    check([e["details"]["action"] for e in events] == ["pinned"] and events[0]["actor"] == "op",
          "one storage event for the pin (the second changed nothing), naming the operator")
    for attempt in (1, 2):
        st, run, _, _ = request("DELETE", f"/api/runs/{run_id}/pin", token=OP)
        check(st == 200 and not run["pinned"], f"unpin ({attempt}): 200, not pinned ({st})")
    check(storage_status()["pinned_runs"] == 0, "unpinned: /api/storage counts no pin")


def delete_samples_checks(run_id):
    """DELETE /api/runs/{id}/samples on an ended run: roles and bad input first (nothing changes),
    then the samples go and the run, its metrics and the record of the deletion stay."""
    before = request("GET", f"/api/runs/{run_id}", token=VIEW)[1]
    for token, path, status in [(VIEW, f"/api/runs/{run_id}/samples", 403), (OP, "/api/runs/99999/samples", 404),
                                (OP, f"/api/runs/{run_id}/samples?all=1", 400)]:
        st, _, _, _ = request("DELETE", path, token=token)
        check(st == status, f"DELETE {path} as {'viewer' if token == VIEW else 'operator'}: {status} ({st})")
    check(request("GET", f"/api/runs/{run_id}", token=VIEW)[1]["sample_count"] == before["sample_count"] > 1000,
          "refused deletes changed nothing")
    st, ans, _, _ = request("DELETE", f"/api/runs/{run_id}/samples", token=OP)
    check(st == 200 and ans["samples_deleted"] == before["sample_count"] and ans["run"]["sample_count"] == 0,
          f"samples of run {run_id} deleted ({st} {ans and ans.get('samples_deleted')})")
    run = request("GET", f"/api/runs/{run_id}", token=VIEW)[1]
    check(run["status"] == before["status"] and run["metrics"]["samples_deleted"]["by"] == "op"
          and run["metrics"]["samples_deleted"]["samples"] == before["sample_count"]
          and all(k in run["metrics"] for k in before["metrics"]),
          "the run and its metrics stay; the metrics record the deletion")
    smp = request("GET", f"/api/runs/{run_id}/samples?channels=y_d_m", token=VIEW)[1]
    check(run["samples"] == "summary" and smp["source"] == "summary" and smp["decimated"]
          and sum(smp["bucket_count"]) == before["sample_count"],
          f"the run still plots from its min/max summary, every sample counted ({smp['source']})")
    st, p, _, _ = request("GET", f"/api/runs/{run_id}/export?format=csv&channels=y_d_m", token=VIEW)
    check(st == 409 and p["field"] == "id" and "deleted" in p["detail"],
          f"CSV export of a run whose samples are gone: 409 saying why ({st} {p and p.get('detail')})")
    st, p, _, _ = request("POST", f"/api/runs/{run_id}/pin", {}, token=OP)
    check(st == 409 and p["field"] == "id", f"pinning a run that keeps no samples: 409 ({st})")
    st, p, _, _ = request("GET", f"/api/runs/{run_id}/export?format=mat", token=VIEW)
    check(st == 409, f".mat export of a run without samples: 409 ({st})")


def state_snapshot():
    """What a refused request must not change."""
    model = request("GET", "/api/model", token=VIEW)[1]
    rig = request("GET", "/api/rig/state", token=VIEW)[1] or {}
    return {"model": (model["id"], model["version"]),
            "gainsets": [g["id"] for g in request("GET", "/api/gainsets?page_size=1000", token=VIEW)[1]["gainsets"]],
            "runs": [r["id"] for r in request("GET", "/api/runs?page_size=1000", token=VIEW)[1]["runs"]],
            "rig": (rig.get("state"), rig.get("active_gainset_id")),
            "control": request("GET", "/api/control", token=VIEW)[1]["holder"]}


def bad_input_sweep(gs_id, run_id):
    """Every endpoint with wrong types, missing fields, out-of-range values, unknown fields and
    parameters, hostile sizes: each answer is problem+json with the expected status, naming the
    field where one is at fault, and nothing changes."""
    big = "x" * 900_000
    J = {"Content-Type": "application/json"}
    cases = [
        # (method, path, body (dict) or raw bytes, expected status, expected field or None)
        ("POST", "/api/control/take", {"force": True}, 400, "force"),
        ("POST", "/api/control/take", b"[]", 400, None),
        ("POST", "/api/control/release", {"who": "op2"}, 400, "who"),
        ("PUT", "/api/model", b"[1,2]", 400, None),
        ("PUT", "/api/model", {}, 400, None),
        ("PUT", "/api/model", {"mass_kg": "heavy"}, 422, "mass_kg"),
        ("POST", "/api/designs", {"method": 5}, 400, "method"),
        ("POST", "/api/designs", {"method": "magic"}, 422, "method"),
        ("POST", "/api/designs", {"method": "lqr", "observer_factor": -4}, 422, "observer_factor"),
        ("POST", "/api/designs", {"method": "lqr", "m_n": 1e400}, 400, None),  # 1e400 is not a JSON double
        ("POST", "/api/designs", {"method": "lqr", "bogus": 1}, 400, "bogus"),
        ("POST", f"/api/gainsets/{gs_id}/activate", b"{\"x\":", 400, None),
        ("POST", "/api/gainsets/99999/activate", {}, 404, None),
        ("POST", "/api/simulations/liftup", {"gainset_id": "1"}, 400, "gainset_id"),
        ("POST", "/api/simulations/liftup", {"gainset_id": 1.5}, 400, "gainset_id"),
        ("POST", "/api/simulations/liftup", {"gainset_id": -3}, 422, "gainset_id"),
        ("POST", "/api/simulations/liftup", {"gainset_id": 18446744073709551615}, 422, "gainset_id"),
        ("POST", "/api/simulations/liftup", {"gainset_id": 99999}, 404, "gainset_id"),
        ("POST", "/api/simulations/liftup", {"gainset_id": gs_id, "duration_s": "long"}, 400, "duration_s"),
        ("POST", "/api/simulations/liftup", {"gainset_id": gs_id, "duration_s": 0.01}, 422, "duration_s"),
        ("POST", "/api/simulations/liftup", {"gainset_id": gs_id, "profile": 3}, 400, "profile"),
        ("POST", "/api/simulations/liftup", {"gainset_id": gs_id, "profile": big}, 422, "profile"),
        ("POST", "/api/simulations/liftup", {"gainset_id": gs_id, "ramp_s": 0}, 422, "ramp_s"),
        ("POST", "/api/simulations/liftup", {"gainset_id": gs_id, "extra": {"a": [1]}}, 400, "extra"),
        ("POST", "/api/simulations/liftup", b"{" + b'"a":' * 40 + b"1" + b"}" * 40, 400, None),
        ("POST", "/api/rig/liftup", {"gainset_id": "x"}, 400, "gainset_id"),
        ("POST", "/api/rig/liftup", {"profile": "zigzag"}, 422, "profile"),
        ("POST", "/api/rig/land", {"now": True}, 400, "now"),
        ("POST", "/api/rig/rotate", {"speed_rpm": "fast"}, 400, "speed_rpm"),
        ("POST", "/api/rig/rotate", {}, 400, "speed_rpm"),
        ("POST", "/api/rig/trip", {"reason": 7}, 400, "reason"),
        ("GET", "/api/runs?kind=liftup&knd=trip", None, 400, "knd"),
        ("GET", "/api/runs?status=sleeping", None, 422, "status"),
        ("GET", "/api/runs?page_size=abc", None, 400, "page_size"),
        ("GET", "/api/runs?page_size=100000", None, 422, "page_size"),
        ("GET", "/api/runs?page_token=garbage", None, 400, "page_token"),
        ("GET", "/api/runs?kind=%00", None, 400, None),  # NUL refused by the URL decoder
        ("GET", "/api/runs/0", None, 404, None),
        ("GET", "/api/runs/99999999999999999999", None, 404, None),
        ("GET", f"/api/runs/{run_id}/samples?channels=nope", None, 422, "channels"),
        ("GET", f"/api/runs/{run_id}/samples?from=abc", None, 400, "from"),
        ("GET", f"/api/runs/{run_id}/samples?from=1e300", None, 422, "from"),
        ("GET", f"/api/runs/{run_id}/samples?to=nan", None, 400, "to"),
        ("GET", f"/api/runs/{run_id}/samples?from=0.5&to=0.1", None, 422, "to"),
        ("GET", f"/api/runs/{run_id}/samples?max_points=1", None, 422, "max_points"),
        ("GET", f"/api/runs/{run_id}/samples?maxpoints=10", None, 400, "maxpoints"),
        ("GET", f"/api/runs/{run_id}/export?format=xml", None, 422, "format"),
        ("GET", f"/api/runs/{run_id}/export?format=csv&channels=y_d_m,nope", None, 422, "channels"),
        ("GET", "/api/runs/99999/export?format=csv", None, 404, None),
        ("GET", "/api/events?kind=party", None, 422, "kind"),
        ("GET", "/api/events?run_id=0", None, 422, "run_id"),
        ("GET", "/api/events?run_id=abc", None, 400, "run_id"),
        ("GET", "/api/events?page_token=zzz", None, 400, "page_token"),
        ("GET", "/api/jobs/abc", None, 404, None),
        ("GET", "/api/models/0", None, 404, None),
    ]
    before = state_snapshot()
    for method, path, body, want, field in cases:
        raw = body if isinstance(body, bytes) else None
        st, p, ctype, text = request(method, path, body if isinstance(body, dict) else None, token=OP,
                                     raw=raw, headers=J if raw is not None else None)
        ok = st == want and ctype.startswith("application/problem+json") and p is not None and p.get("status") == st
        if field is not None:
            ok = ok and p.get("field") == field
        ok = ok and len(text) < 4000  # client input is not echoed back at length
        check(ok, f"{method} {path[:70]} → {want}{' field ' + field if field else ''} "
                  f"(got {st} {(p or {}).get('field')} {(p or {}).get('detail', '')[:90]!r})")
    check(state_snapshot() == before, "the refused requests changed nothing (model, gain sets, runs, rig, control)")


def liftup_for_crash():
    """Lifts the twin and waits until the recording has committed chunks; returns the run id."""
    request("POST", "/api/control/take", {}, token=OP)
    gs = request("GET", "/api/gainsets", token=VIEW)[1]["gainsets"][0]
    if request("GET", "/api/rig/state", token=VIEW)[1]["state"] == "tripped":
        request("POST", "/api/rig/reset", {}, token=OP)
    st, lift, _, _ = request("POST", "/api/rig/liftup", {"gainset_id": gs["id"]}, token=OP)
    check(st == 202 and lift.get("run_id"), f"lift-up accepted and recording ({st} {lift})")
    if st != 202:
        return None
    # stream: a full-rate client sees frames while levitating
    s, st, _ = ws_connect("/api/stream", ["bc.stream.v1", "bearer." + VIEW])
    ws_recv(s)
    ws_send_text(s, json.dumps({"op": "subscribe", "channels": ["y_d_m"], "rate_hz": 20000}))
    frames = 0
    deadline = time.time() + 5
    while time.time() < deadline and frames < 20:
        op, data = ws_recv(s)
        frames += op == 2
    s.close()
    check(frames >= 20, f"full-rate WS client received telemetry frames ({frames})")
    time.sleep(1.0)
    state = request("GET", "/api/rig/state", token=VIEW)[1]
    check(state["state"] == "levitating", f"twin levitating after lift-up ({state['state']}, last trip {state.get('last_trip')})")
    return lift["run_id"]


if __name__ == "__main__":
    sys.exit(main())
