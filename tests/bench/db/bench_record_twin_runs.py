#!/usr/bin/env python3
"""Records the runs the storage benchmark measures (bench_db_codec): bc-server on the twin in
virtual time lifts the rotor, holds it levitating, identifies (a short stepped-sine plan), rotates
and lands; the database with its lift-up, identification and rotation runs is copied to OUT.

  bench_record_twin_runs.py --server build/dev/server/bc-server --out /tmp/twin.sqlite
  bench_record_twin_runs.py --server ... --out /tmp/ecat.sqlite --ethercat build/dev/tools/ecat-virtual-rig/ecat-virtual-rig

--ethercat runs the same over real EtherCAT frames: this script re-executes itself in a private
network namespace (root, `unshare -n`) with a veth pair, the virtual rig on one end and bc-server
(--rig ethercat:ecm) on the other. Python standard library only."""
import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.abspath(os.path.join(HERE, "..", "..", ".."))
sys.path.insert(0, os.path.join(REPO, "tests", "integration", "server"))
import test_process as sp  # noqa: E402  (Server, request)


def req(method, path, body=None, token=sp.OP):
    return sp.request(method, path, body, token=token)


def wait(pred, timeout_s, what):
    value = sp.wait_until(pred, timeout_s, 0.1)
    if value is None:
        raise RuntimeError("timed out waiting for " + what)
    return value


def healthy():
    try:
        return req("GET", "/api/health", token=None)[0] == 200
    except OSError:
        return False


def rig_time_s():
    return req("GET", "/api/rig/state", token=sp.VIEW)[1].get("time_s", 0.0)


def hold(seconds):
    """Waits `seconds` of rig time (virtual time runs as fast as the CPU allows)."""
    start = rig_time_s()
    wait(lambda: rig_time_s() - start >= seconds, 600, f"{seconds} s of rig time")


def drive(levitate_s, rotate_s):
    req("POST", "/api/control/take", {})
    st, gs, _, _ = req("POST", "/api/designs", {"method": "lqr", "m_n": 25e-6, "u_max_a": 2.0,
                                               "integral_weight": 1e6, "observer_factor": 4})
    assert st == 201 and gs["stable"], (st, gs)
    req("POST", f"/api/gainsets/{gs['id']}/activate", {})
    st, lift, _, _ = req("POST", "/api/rig/liftup", {"gainset_id": gs["id"], "profile": "ramp", "ramp_s": 0.2})
    assert st == 202, (st, lift)
    wait(lambda: req("GET", "/api/rig/state", token=sp.VIEW)[1]["state"] == "levitating", 120, "levitation")
    hold(levitate_s)
    st, ident, _, _ = req("POST", "/api/identifications", {
        "inputs": ["x_D", "y_D", "x_ND", "y_ND"], "f_min_hz": 10, "f_max_hz": 700, "points": 8,
        "extra_frequencies_hz": [560, 580, 600, 620, 640]})
    assert st == 202, (st, ident)
    wait(lambda: req("GET", f"/api/identifications/{ident['run_id']}", token=sp.VIEW)[1]["status"] != "running",
         900, "the identification")
    st, rot, _, _ = req("POST", "/api/rig/rotate", {"speed_rpm": 300})
    assert st == 202, (st, rot)
    hold(rotate_s)
    req("POST", "/api/rig/rotate", {"speed_rpm": 0})
    hold(1.0)
    req("POST", "/api/rig/land", {})
    wait(lambda: req("GET", "/api/rig/state", token=sp.VIEW)[1]["state"] in ("idle", "landed", "ready"), 120,
         "landing")
    runs = req("GET", "/api/runs?page_size=50", token=sp.VIEW)[1]
    for r in runs.get("runs", []):
        print(f"run {r['id']}: {r['kind']} {r['status']}, {r['sample_count']} samples")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--server", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--ethercat", help="ecat-virtual-rig binary: record over EtherCAT frames")
    ap.add_argument("--levitate-s", type=float, default=10.0)
    ap.add_argument("--rotate-s", type=float, default=10.0)
    ap.add_argument("--in-namespace", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.ethercat and not args.in_namespace:
        return subprocess.call(["unshare", "-n", sys.executable, os.path.abspath(__file__), "--in-namespace"] +
                               sys.argv[1:])
    tmp = tempfile.mkdtemp(prefix="bc_record_")
    rig = None
    try:
        port = sp.free_port()
        extra = []
        if args.ethercat:
            subprocess.check_call("ip link set lo up && ip link add ecm type veth peer name ecs && "
                                  "ip link set ecm up && ip link set ecs up", shell=True)
            config = os.path.join(REPO, "config")
            rig = subprocess.Popen([args.ethercat, "--interface", "ecs", "--config", config + "/ethercat.json",
                                    "--backend", "twin", "--rig-sim", config + "/rig-sim.json"],
                                   stdout=open(os.path.join(tmp, "rig.out"), "w"), stderr=subprocess.STDOUT)
            time.sleep(0.5)
            extra = ["--rig", "ethercat:ecm"]
        sp.PORT = port
        with open(os.path.join(tmp, "server.json"), "w") as f:
            json.dump({"bind": "127.0.0.1", "port": port, "control_lease_s": 900,
                       "tokens": [{"name": "op", "role": "operator", "token": sp.OP},
                                  {"name": "viewer", "role": "viewer", "token": sp.VIEW}]}, f)
        server = subprocess.Popen(
            [args.server, "--server-config", os.path.join(tmp, "server.json"), "--config", os.path.join(REPO, "config"),
             "--port", str(port), "--db", os.path.join(tmp, "bc.sqlite"), "--web", os.path.join(REPO, "web"),
             "--rig-clock", "virtual"] + extra,
            stdout=open(os.path.join(tmp, "server.log"), "w"), stderr=subprocess.STDOUT, cwd=REPO)
        try:
            wait(lambda: server.poll() is None and healthy(), 60, "bc-server")
            drive(args.levitate_s, args.rotate_s)
        finally:
            server.terminate()
            server.wait(timeout=60)
        shutil.copy(os.path.join(tmp, "bc.sqlite"), args.out)
        print("recorded", args.out)
        return 0
    finally:
        if rig:
            rig.terminate()
            rig.wait()
        shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
