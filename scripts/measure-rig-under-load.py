#!/usr/bin/env python3
"""Measures the server's realtime loop on a loaded machine (the figures in docs/realtime.md).

  scripts/measure-rig-under-load.py --server build/release/server/bc-server [--load-build-dir DIR]
      [--landed-s 60] [--levitate-s 60] [--rig sim|ethercat] [--no-load]

1. Optionally starts a parallel compile of this project (`ninja -j2` in a fresh build directory,
   ccache off) so both cores are busy, as on a developer's desktop; it is stopped at the end.
2. Starts the server on the wall clock (`--rig sim`: the twin, as scripts/start.sh does; `--rig
   ethercat`: the script re-runs itself in a private network namespace with ecat-virtual-rig on a
   veth pair, the master on the wall clock), with its own database and tokens in a temporary
   directory.
3. Landed: the server process's CPU time over --landed-s seconds (from /proc/PID/stat; the same
   figure as `pidstat -p PID`), per wall second, in % of one core.
4. Lift-up with an LQR design, held --levitate-s seconds of wall time: trips, overruns, late
   wake-ups, dropped telemetry and the state at the end, and the CPU while levitated.
Prints one JSON object. Needs root for --rig ethercat (network namespace, raw sockets).
"""
import argparse
import http.client
import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time

OP = "operator-token-measure-0123456789"


def free_port():
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    return port


def request(port, method, path, body=None):
    conn = http.client.HTTPConnection("127.0.0.1", port, timeout=60)
    headers = {"Authorization": "Bearer " + OP}
    data = None
    if body is not None:
        data = json.dumps(body).encode()
        headers["Content-Type"] = "application/json"
    conn.request(method, path, body=data, headers=headers)
    res = conn.getresponse()
    text = res.read()
    conn.close()
    return res.status, (json.loads(text) if text and text[:1] in b"{[" else None)


def cpu_seconds(pid):
    """utime + stime of the process and all its threads, s."""
    with open(f"/proc/{pid}/stat") as f:
        fields = f.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def cpu_percent_over(pid, seconds):
    c0, t0 = cpu_seconds(pid), time.monotonic()
    time.sleep(seconds)
    return 100.0 * (cpu_seconds(pid) - c0) / (time.monotonic() - t0)


def load_average():
    with open("/proc/loadavg") as f:
        return [float(x) for x in f.read().split()[:3]]


def main():
    repo = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    ap = argparse.ArgumentParser()
    ap.add_argument("--server", required=True)
    ap.add_argument("--rig", choices=["sim", "ethercat"], default="sim")
    ap.add_argument("--virtual-rig", help="ecat-virtual-rig binary (with --rig ethercat)")
    ap.add_argument("--landed-s", type=float, default=60.0)
    ap.add_argument("--levitate-s", type=float, default=60.0)
    ap.add_argument("--no-load", action="store_true", help="do not start the parallel compile")
    ap.add_argument("--load-build-dir", default=None)
    args = ap.parse_args()
    if args.rig == "ethercat" and os.environ.get("BC_MEASURE_IN_NETNS") != "1":
        os.execvpe("unshare", ["unshare", "-n", sys.executable] + sys.argv,
                   dict(os.environ, BC_MEASURE_IN_NETNS="1"))

    tmp = tempfile.mkdtemp(prefix="bc-measure-")
    load = rig = server = None
    out = {"rig": args.rig, "load_average_start": load_average()}
    try:
        if not args.no_load:
            build_dir = args.load_build_dir or os.path.join(tmp, "load-build")
            env = dict(os.environ, CCACHE_DISABLE="1")
            subprocess.run(["cmake", "-S", repo, "-B", build_dir, "-G", "Ninja", "-DCMAKE_BUILD_TYPE=Release"],
                           check=True, stdout=subprocess.DEVNULL, env=env)
            load = subprocess.Popen(["ninja", "-C", build_dir, "-j2"], stdout=subprocess.DEVNULL,
                                    stderr=subprocess.DEVNULL, env=env, start_new_session=True)
            time.sleep(20)  # both cores compiling
        port = free_port()
        with open(os.path.join(tmp, "server.json"), "w") as f:
            json.dump({"bind": "127.0.0.1", "port": port, "control_lease_s": 600,
                       "tokens": [{"name": "op", "role": "operator", "token": OP}]}, f)
        cmd = [args.server, "--server-config", os.path.join(tmp, "server.json"), "--config",
               os.path.join(repo, "config"), "--port", str(port), "--db", os.path.join(tmp, "bc.sqlite"),
               "--web", os.path.join(repo, "web")]
        rig_args = ["--rig", "sim"]
        if args.rig == "ethercat":
            # This process is in a network namespace of its own (re-executed under `unshare -n`):
            # a veth pair, the virtual rig on one end, the server's master on the other, on the wall
            # clock (the hardware's mode: deadlines and spinning).
            if not args.virtual_rig:
                sys.exit("--rig ethercat needs --virtual-rig")
            subprocess.run("ip link set lo up && ip link add ecm type veth peer name ecs && "
                           "ip link set ecm up && ip link set ecs up", shell=True, check=True)
            rig = subprocess.Popen([args.virtual_rig, "--interface", "ecs", "--config",
                                    os.path.join(repo, "config", "ethercat.json"), "--backend", "twin", "--rig-sim",
                                    os.path.join(repo, "config", "rig-sim.json"), "--fifo", "70"],
                                   stdout=subprocess.DEVNULL, stderr=open(os.path.join(tmp, "rig.err"), "w"))
            time.sleep(0.3)
            rig_args = ["--rig", "ethercat:ecm", "--rig-clock", "wall"]
        server = subprocess.Popen(cmd + rig_args, stdout=open(os.path.join(tmp, "server.log"), "w"),
                                  stderr=subprocess.STDOUT, cwd=repo)
        for _ in range(600):
            try:
                if request(port, "GET", "/api/health")[0] == 200:
                    break
            except OSError:
                pass
            time.sleep(0.1)
        else:
            raise RuntimeError("server not healthy; see " + os.path.join(tmp, "server.log"))
        state0 = request(port, "GET", "/api/rig/state")[1]
        if state0.get("state") == "tripped":
            request(port, "POST", "/api/control/take", {})
            request(port, "POST", "/api/rig/reset", {})
        out["landed_cpu_percent_of_one_core"] = round(cpu_percent_over(server.pid, args.landed_s), 2)
        out["landed_window_s"] = args.landed_s
        request(port, "POST", "/api/control/take", {})
        st, design = request(port, "POST", "/api/designs", {"method": "lqr", "m_n": 25e-6, "u_max_a": 2.0,
                                                             "integral_weight": 1e6})
        if st != 201:
            raise RuntimeError(f"design: {st} {design}")
        request(port, "POST", f"/api/gainsets/{design['id']}/activate", {})
        before = request(port, "GET", "/api/rig/state")[1]
        st, lift = request(port, "POST", "/api/rig/liftup", {"gainset_id": design["id"]})
        if st != 202:
            raise RuntimeError(f"liftup: {st} {lift}")
        c0, t0 = cpu_seconds(server.pid), time.monotonic()
        time.sleep(args.levitate_s)
        out["levitated_cpu_percent_of_one_core"] = round(100.0 * (cpu_seconds(server.pid) - c0) / (time.monotonic() - t0), 2)
        after = request(port, "GET", "/api/rig/state")[1]
        out["levitate_window_s"] = args.levitate_s
        out["state_after_levitate"] = after["state"]
        out["last_trip"] = after.get("last_trip")
        for k in ("trips", "overruns", "late_wakeups", "dropped_telemetry", "cycles", "touchdowns"):
            out[k + "_during_levitation"] = after["counters"][k] - before["counters"][k]
        out["max_wake_latency_ns"] = after["counters"]["max_wake_latency_ns"]
        out["loop_time_s_during_levitation"] = round(after["time_s"] - before["time_s"], 3)
        out["counters_at_start"] = state0["counters"]
        request(port, "POST", "/api/rig/land", {})
        time.sleep(1.0)
        out["load_average_end"] = load_average()
    finally:
        if server is not None:
            server.send_signal(signal.SIGTERM)
            try:
                server.wait(timeout=30)
            except subprocess.TimeoutExpired:
                server.kill()
        if rig is not None:
            rig.send_signal(signal.SIGTERM)
            rig.wait()
        if load is not None:
            os.killpg(load.pid, signal.SIGTERM)
            load.wait()
        shutil.rmtree(tmp, ignore_errors=True)
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
