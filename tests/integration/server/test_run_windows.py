#!/usr/bin/env python3
"""Each lift-up run records exactly its own window. The real bc-server runs lift → trip → reset →
lift → land → lift → land on the twin (virtual rig clock), or with --ecat-rig over EtherCAT against
ecat-virtual-rig on a veth pair in a network namespace of its own (lockstep). For every run:
its first stored sample is the first cycle its lift command is in effect (the cycle after the
answer's and the command event's `cycle`), in state lifting; no sample from before it; the run ends with the right status
and cause; its lift-up metrics come from that window (levitating within the window, settling
inside the window, not the previous run's trip or landing). Python standard library only."""
import argparse
import os
import subprocess
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import test_process as sp  # noqa: E402  (Server, request, check)

OP, VIEW = sp.OP, sp.VIEW
check = sp.check
STATE_LIFTING = 1  # rt::control::RigState numbering (rig_state.hpp): landed 0, lifting 1, ...


def req(method, path, body=None, token=OP):
    return sp.request(method, path, body, token=token)


state = sp.rig_state
wait_state = sp.wait_state


wait_run_closed = sp.wait_run


def wait_loop_time(seconds, timeout_s=120.0):
    """Waits until `seconds` of the loop's time have passed (lockstep runs slower than the wall)."""
    start = state()["time_s"]
    deadline = time.time() + timeout_s
    while time.time() < deadline and state()["time_s"] < start + seconds:
        time.sleep(0.05)


def float32_ulp(n):
    """Spacing of float32 around n: the stored `cycle` channel is float32 (exact below 2^24)."""
    e = max(0, int(n).bit_length() - 24)
    return 2 ** e


def lift(gs_id):
    st, body, _, _ = req("POST", "/api/rig/liftup", {"gainset_id": gs_id, "profile": "ramp", "ramp_s": 0.2})
    check(st == 202 and body.get("run_id"), f"lift-up accepted ({st} {body})")
    return body if st == 202 else None


def check_run_window(label, answer, want_status, want_detail):
    run = wait_run_closed(answer["run_id"])
    check(run["status"] == want_status and want_detail in (run["status_detail"] or ""),
          f"{label}: run {run['id']} ended {run['status']} '{run['status_detail']}' (want {want_status}, '{want_detail}')")
    cmd_cycle = answer["cycle"]
    # The loop applies a command at the end of the cycle `cycle` (rig_loop.cpp, step 8): the first
    # cycle the rotor is lifting, and so the run's first sample, is the next one.
    first_cycle = cmd_cycle + 1
    # The command event says the same cycle as the answer.
    events = req("GET", f"/api/events?kind=command&page_size=200", token=VIEW)[1]["events"]
    lifts = [e for e in events if e["details"].get("command") == "lift" and e.get("run_id") == run["id"]]
    check(len(lifts) == 1 and lifts[0]["details"]["cycle"] == cmd_cycle,
          f"{label}: one lift command event for the run, at cycle {cmd_cycle} ({[e['details'].get('cycle') for e in lifts]})")
    st, first, _, _ = req("GET", f"/api/runs/{run['id']}/samples?channels=cycle,state,time_s&from=0&to=0.002&max_points=100",
                          token=VIEW)
    check(st == 200 and not first["decimated"] and first["values"][0],
          f"{label}: first samples readable ({st})")
    if st != 200 or not first["values"][0]:
        return run
    cycles, states = first["values"][0], first["values"][1]
    ulp = float32_ulp(first_cycle)
    check(abs(cycles[0] - first_cycle) <= ulp,
          f"{label}: first stored sample is the first cycle after the command ({cycles[0]:.0f} vs {first_cycle}, "
          f"{(cycles[0] - first_cycle) / 20000:+.4f} s; float32 spacing {ulp})")
    check(states[0] == STATE_LIFTING, f"{label}: first stored sample is in state lifting ({states[0]})")
    check(all(b - a == 1 for a, b in zip(cycles, cycles[1:])) or ulp > 1,
          f"{label}: consecutive cycles from the command on")
    metrics = run["metrics"]
    check(metrics.get("samples", 0) > 0 and "liftup" in metrics, f"{label}: metrics carry the lift-up window")
    lev = metrics.get("levitating_after_s")
    check(lev is not None and 0.0 < lev < 0.8,
          f"{label}: levitating {lev} s after the lift command (inside the 0.8 s metric window)")
    liftup = metrics.get("liftup", {})
    for e, end in enumerate(liftup.get("ends", [])):
        check(end["settling_time_s"] is not None and 0.0 < end["settling_time_s"] < 0.8,
              f"{label}: end {e} settles inside the window ({end['settling_time_s']} s)")
    check(not any("did not reach levitating" in f for f in liftup.get("failures", [])),
          f"{label}: metrics do not report a levitated run as not levitating ({liftup.get('failures')})")
    return run


def sequence(gs_id):
    """lift → trip → reset → lift → land → lift → land; then each run's window."""
    checked = []
    try:
        a = lift(gs_id)
        if not a:
            return
        checked.append(("run A (lift → trip)", a, "failed", "trip: commanded"))
        s = wait_state({"levitating", "tripped"})
        check(s["state"] == "levitating", f"run A levitates ({s['state']}, last trip {s.get('last_trip')})")
        wait_loop_time(1.0)
        st, trip, _, _ = req("POST", "/api/rig/trip", {"reason": "test: trip while levitated"})
        check(st == 200, f"trip ({st})")
        st, _, _, _ = req("POST", "/api/rig/reset", {})
        check(st == 200, f"reset ({st})")
        b = lift(gs_id)  # at once: the previous run's trip and landing are still in the pump's backlog
        if not b:
            return
        checked.append(("run B (reset → lift → land)", b, "completed", ""))
        s = wait_state({"levitating", "tripped"})
        check(s["state"] == "levitating", f"run B levitates ({s['state']})")
        wait_loop_time(1.0)
        st, _, _, _ = req("POST", "/api/rig/land", {})
        check(st in (200, 202), f"land ({st})")
        wait_state({"landed"})
        c = lift(gs_id)  # at once after the loop reports landed
        if not c:
            return
        checked.append(("run C (land → lift → land)", c, "completed", ""))
        s = wait_state({"levitating", "tripped"})
        check(s["state"] == "levitating", f"run C levitates ({s['state']})")
        wait_loop_time(1.0)
        req("POST", "/api/rig/land", {})
        wait_state({"landed"})
    finally:
        for args in checked:
            check_run_window(*args)


def checks(server, tmp, args):
    """The sequence against `server`; over EtherCAT with ecat-virtual-rig on a veth pair first."""
    rig = None
    try:
        if args.ecat_rig:
            subprocess.run("ip link set lo up && ip link add ecm type veth peer name ecs && "
                           "ip link set ecm up && ip link set ecs up", shell=True, check=True)
            config = os.path.join(args.repo, "config")
            rig = subprocess.Popen([args.ecat_rig, "--interface", "ecs", "--config", os.path.join(config, "ethercat.json"),
                                    "--backend", "twin", "--rig-sim", os.path.join(config, "rig-sim.json"), "--fifo", "70"],
                                   stdout=open(os.path.join(tmp, "rig.json"), "w"),
                                   stderr=open(os.path.join(tmp, "rig.err"), "w"))
            time.sleep(0.3)  # the rig's socket is open
            server.extra_args = ["--rig", "ethercat:ecm"]
        server.start()
        req("POST", "/api/control/take", {})
        st, gs, _, _ = req("POST", "/api/designs", {"method": "lqr", "m_n": 25e-6, "u_max_a": 2.0,
                                                    "integral_weight": 1e6, "observer_factor": 4})
        check(st == 201 and gs["stable"], "LQR designed")
        if st == 201:
            sequence(gs["id"])
        check(server.stop() == 0, "SIGTERM: clean exit")
    finally:
        if rig:
            rig.terminate()
            rig.wait(timeout=20)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--server", required=True)
    ap.add_argument("--repo", required=True)
    ap.add_argument("--ecat-rig", help="ecat-virtual-rig binary: run the sequence over EtherCAT (lockstep)")
    ap.add_argument("--in-namespace", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.ecat_rig and not args.in_namespace:
        # A network namespace of its own (root: the namespace alone; else a user namespace too).
        unshare = ["unshare", "--net"] if os.geteuid() == 0 else ["unshare", "-rn"]
        probe = subprocess.run(unshare + ["true"], capture_output=True, text=True)
        if probe.returncode != 0:
            return sp.skip(f"no network namespace here ({probe.stderr.strip()})")
        return subprocess.call(unshare + [sys.executable] + sys.argv + ["--in-namespace"])
    return sp.run_server_test(args, "bc-run-windows-", lambda server, tmp: checks(server, tmp, args))


if __name__ == "__main__":
    sys.exit(main())
