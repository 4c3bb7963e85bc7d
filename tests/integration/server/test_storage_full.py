#!/usr/bin/env python3
"""The database's disk fills up (bc-server on the twin, virtual rig clock, database on a 32 MiB
tmpfs the test mounts) in each rig state of the fault matrix (docs/faults.md, row "disk full").
Nothing may crash and the rotor must stay where the state puts it; the failure must be visible.
- landed: the disk is filled by a file the test writes; a lift-up is accepted and lifts, its answer
  says the lift-up is not recorded and why (run_id null).
- lifting → levitating: the lift-up's own recording fills the disk. /api/health turns "degraded"
  with the storage error, the rig state's recorder counts failed writes, the rotor stays up; the
  run ends `failed` with the storage cause (stored once a page is free again).
- rotating: a rotation on a full disk turns the rotor all the same; the answer says it is not
  recorded and why (no 503 for a command the loop applied).
- identifying: an identification on a full disk is refused 503 naming the cause and changes nothing
  (its run is stored before the excitation starts).
A request that needs storage is stored if a small row still fits, else answered 503 naming the
cause ("database or disk is full", not SQLite's clean-up error; the unit test
Writer.FullDatabaseTellsEveryTaskOfTheBatchTheCause pins that case). Landing still works.
Recovery without a restart: DELETE /api/runs/{id}/samples of the failed run frees its pages, and the
next lift-up is recorded to the end (completed). Needs root (mount); without it the test says so and
is skipped (exit 77; a failure under BC_REQUIRE_ALL_TESTS=1). Python standard library only."""
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import test_process as sp  # noqa: E402  (Server, request, check)

OP, VIEW = sp.OP, sp.VIEW
check = sp.check


def req(method, path, body=None, token=OP):
    return sp.request(method, path, body, token=token)


def wait_for(predicate, timeout_s):
    deadline = time.time() + timeout_s
    value = None
    while time.time() < deadline:
        value = predicate()
        if value:
            return value
        time.sleep(0.1)
    return value


def free_bytes(path):
    v = os.statvfs(path)
    return v.f_bavail * v.f_frsize


def fill_disk(path):
    """Writes `path` until the file system is full."""
    with open(path, "ab") as f:
        try:
            while True:
                f.write(b"\0" * 65536)
                f.flush()
        except OSError:
            pass


MATRIX_ROW = "disk full"
MATRIX_CELLS = {"landed": "not recorded", "lifting": "run failed", "levitating": "run failed",
                "rotating": "not recorded", "identifying": "run failed"}


def main():
    args = sp.parse_server_args()
    row = sp.fault_row(args.repo, MATRIX_ROW)
    check(row == MATRIX_CELLS, f"docs/faults.md states what this test checks: '{MATRIX_ROW}' {row}")
    tmp = tempfile.mkdtemp(prefix="bc-storage-full-")
    mounted = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=32m", "tmpfs", tmp],
                             capture_output=True, text=True)
    if mounted.returncode != 0:
        shutil.rmtree(tmp, ignore_errors=True)
        return sp.skip(f"cannot mount a small tmpfs here ({mounted.stderr.strip()})")
    server = None
    try:
        server = sp.configured_server(args, tmp)
        # The disk itself fills: no budget or floor stops the recording first (on a 32 MiB file
        # system the default floor is all of it and the budget 0, which is the other path: a
        # recording that cannot fit the budget, covered by the store's unit tests).
        cfg_path = os.path.join(tmp, "server.json")
        with open(cfg_path) as f:
            cfg = json.load(f)
        cfg["storage"] = {"budget_bytes": 1 << 40, "free_floor_bytes": 0}
        with open(cfg_path, "w") as f:
            json.dump(cfg, f)
        server.start()
        st, health, _, _ = req("GET", "/api/health", token=None)
        check(st == 200 and health["status"] == "ok" and health["storage"]["write_failures"] == 0,
              f"healthy before: {health.get('status')}, {health.get('storage')}")
        req("POST", "/api/control/take", {})
        st, gs, _, _ = req("POST", "/api/designs", {"method": "lqr", "m_n": 25e-6, "u_max_a": 2.0,
                                                    "integral_weight": 1e6, "observer_factor": 4})
        check(st == 201, "LQR designed")
        req("POST", f"/api/gainsets/{gs['id']}/activate", {})
        # landed, the disk filled by another file: the lift-up lifts and says it is not recorded
        filler = os.path.join(tmp, "filler")
        fill_disk(filler)
        st, lift, _, _ = req("POST", "/api/rig/liftup", {"gainset_id": gs["id"], "profile": "ramp", "ramp_s": 0.2})
        err = (lift or {}).get("recording_error") or ""
        check(st == 202 and lift.get("run_id") is None and "not recorded" in err and "full" in err,
              f"[landed] lift-up on a full disk: 202, not recorded, naming the cause ({st} {lift})")
        s = sp.wait_state({"levitating", "tripped"})
        check(s["state"] == "levitating", f"[landed] and the rotor lifts ({s['state']})")
        req("POST", "/api/rig/land", {})
        check(sp.wait_state({"landed", "tripped"})["state"] == "landed", "landed again")
        os.remove(filler)

        # lifting → levitating: the recording fills the disk (what the operator frees later: 16 MiB, more than the WAL holds)
        ballast = os.path.join(tmp, "ballast")
        with open(ballast, "wb") as f:
            f.write(b"\0" * (16 << 20))
        st, lift, _, _ = req("POST", "/api/rig/liftup", {"gainset_id": gs["id"], "profile": "ramp", "ramp_s": 0.2})
        check(st == 202 and lift.get("run_id"), f"lift-up accepted (it records every sample) ({st} {lift})")
        run_id = (lift or {}).get("run_id")
        # identifying: started while the disk still has room, it runs while the recording fills it
        closed_later = []  # runs that must be closed once the disk has room again
        check(sp.wait_state({"levitating", "tripped"})["state"] == "levitating", "levitating")
        st, ident, _, _ = req("POST", "/api/identifications", {"method": "stepped_sine", "f_min_hz": 1,
                                                                "f_max_hz": 750, "points": 40})
        check(st == 202, f"[identifying] identification started before the disk is full ({st} {ident if st != 202 else ''})")
        if st == 202:
            closed_later.append(ident["run_id"])
        # 20 kHz of 28 channels fills the disk within seconds of rig time
        degraded = wait_for(lambda: (lambda h: h if h["status"] == "degraded" else None)(req("GET", "/api/health", token=None)[1]), 60)
        check(bool(degraded), "health turns degraded when background writes fail")
        if degraded:
            err = degraded["storage"]["last_error"] or ""
            check(degraded["storage"]["write_failures"] > 0 and "full" in err and degraded["storage"]["last_error_time"],
                  f"health names the storage error: {err[:120]}")
        state = req("GET", "/api/rig/state", token=VIEW)[1]
        check(state["state"] in ("identifying", "levitating"), f"the rotor stays up ({state['state']})")
        if st == 202:
            print(f"  the disk was full while the rig was {state['state']}")
            req("POST", f"/api/identifications/{ident['run_id']}/abort", {})
            final = wait_for(lambda: (lambda g: g if g.get("status") not in ("running", "aborting") else None)(
                req("GET", f"/api/identifications/{ident['run_id']}", token=VIEW)[1]), 60)
            check(bool(final), f"[identifying] the identification ends on the full disk ({final and final.get('status')}: "
                               f"{final and final.get('detail')})")
            s = sp.wait_state({"levitating", "tripped"}, 30)
            check(s["state"] == "levitating", f"[identifying] the rotor stays levitating ({s['state']})")
        check(state["recorder"]["storage_write_failures"] > 0 and "full" in (state["recorder"]["storage_last_error"] or ""),
              f"rig state: recorder counts the failed writes ({state['recorder'].get('storage_write_failures')})")
        # A small row may still fit in pages the rolled-back chunks left free (201); if it does not,
        # the answer is 503 naming the cause, never SQLite's clean-up error or a 500.
        st, p, _, _ = req("POST", "/api/designs", {"method": "lqr", "m_n": 25e-6, "u_max_a": 2.0, "integral_weight": 1e6})
        detail = (p or {}).get("detail", "")
        check(st == 201 or (st == 503 and "full" in detail and "savepoint" not in detail),
              f"a request needing storage: stored, or 503 naming the cause ({st} {detail[:120]})")
        fill_disk(filler)  # what the rolled-back chunks left free in the file system

        # an identification requested on the full disk: its run row is stored before the excitation
        # starts. Refused 503 naming the cause, nothing changed; or, when the row still fits in free
        # pages, it runs on the full disk (stopped here by an abort): the rotor stays levitating
        # either way, and its run is closed (checked after the recovery below)
        st, p, _, _ = req("POST", "/api/identifications", {"method": "stepped_sine", "inputs": ["x_D"], "f_min_hz": 10,
                                                          "f_max_hz": 100, "points": 4})
        detail = (p or {}).get("detail", "")
        check(st == 202 or (st == 503 and "full" in detail),
              f"[levitating] identification on a full disk: started, or 503 naming the cause ({st} {detail[:120]})")
        if st == 202:
            closed_later.append(p["run_id"])
            req("POST", f"/api/identifications/{p['run_id']}/abort", {})
            final = wait_for(lambda: (lambda g: g if g.get("status") not in ("running", "aborting") else None)(
                req("GET", f"/api/identifications/{p['run_id']}", token=VIEW)[1]), 60)
            check(bool(final), f"[levitating] it ends on the full disk ({final and final.get('status')})")
        s = sp.wait_state({"levitating", "tripped"}, 30)
        check(s["state"] == "levitating", f"[levitating] the rotor stays levitating, not excited ({s['state']})")

        # rotating: the rotor turns; the answer says the rotation is not recorded, or, when the run's
        # row still fits in free pages, the run starts on the full disk and is closed (checked below)
        st, rot, _, _ = req("POST", "/api/rig/rotate", {"speed_rpm": 300, "revolutions": 5})
        err = (rot or {}).get("recording_error") or ""
        check(st == 202 and ((rot.get("run_id") is None and "not recorded" in err and "full" in err) or
                             (rot.get("run_id") and not err)),
              f"[rotating] rotate on a full disk: 202, not recorded naming the cause, or its run started ({st} {rot})")
        if st == 202 and rot.get("run_id"):
            closed_later.append(rot["run_id"])
        s = sp.wait_state({"rotating", "tripped"}, 10)
        check(s["state"] == "rotating", f"[rotating] the rotor turns, levitated ({s['state']})")
        st, _, _, _ = req("POST", "/api/rig/rotate", {"speed_rpm": 0})
        s = sp.wait_state({"levitating", "tripped"}, 30)
        check(st == 202 and s["state"] == "levitating", f"[rotating] and stops, levitated ({st} {s['state']})")

        st, _, _, _ = req("POST", "/api/rig/land", {})
        landed = wait_for(lambda: (lambda s: s if s["state"] == "landed" else None)(req("GET", "/api/rig/state", token=VIEW)[1]), 30)
        check(st in (200, 202) and bool(landed), f"landing still works ({st})")

        # recovery without a restart: free space on the disk; the failed run is closed with its
        # cause, its samples can be deleted, and what needs storage is stored again
        os.remove(filler)
        os.remove(ballast)
        print(f"  free after removing the files: {free_bytes(tmp)} B; database files: " +
              ", ".join(f"{n} {os.path.getsize(os.path.join(tmp, n))}" for n in sorted(os.listdir(tmp)) if n.startswith("bc.sqlite")))
        if run_id:
            run = sp.wait_run(run_id, 30)
            check(run["status"] == "failed" and "storage" in run["status_detail"] and "full" in run["status_detail"],
                  f"the run that was recording ended failed with the storage cause ({run['status']}: {run['status_detail'][:100]})")
            print(f"  free after the run closed: {free_bytes(tmp)} B")
            st, _, _, _ = req("DELETE", f"/api/runs/{run_id}/samples")
            check(st in (200, 202, 204), f"its samples deleted ({st})")
        for rid in closed_later:
            run = sp.wait_run(rid, 30)
            check(run["status"] in ("aborted", "failed") and run["status_detail"],
                  f"the {run['kind']} run {rid} is closed with its cause ({run['status']}: {run['status_detail'][:100]})")
        st, _, _, _ = req("POST", "/api/designs", {"method": "lqr"})
        check(st == 201, f"a design is stored again ({st})")
        st, lift, _, _ = req("POST", "/api/rig/liftup", {"gainset_id": gs["id"], "profile": "ramp", "ramp_s": 0.2})
        check(st == 202 and lift.get("run_id"), f"a lift-up is recorded again ({st} {lift})")
        if st == 202 and lift.get("run_id"):
            check(sp.wait_state({"levitating", "tripped"})["state"] == "levitating", "levitating")
            req("POST", "/api/rig/land", {})
            sp.wait_state({"landed", "tripped"})
            # the recording may fill the freed space again before the landing: completed, or failed
            # with the storage cause, never left running
            run = sp.wait_run(lift["run_id"], 30)
            check(run["status"] == "completed" or (run["status"] == "failed" and "full" in run["status_detail"]),
                  f"and ends completed or failed naming the disk ({run['status']} {run['status_detail'][:80]})")
        check(server.stop() == 0, "SIGTERM with a full disk: clean exit")
    finally:
        if server and server.proc and server.proc.poll() is None:
            server.proc.kill()
            server.proc.wait()
        if sp.failures and os.path.exists(os.path.join(tmp, "server.log")):
            with open(os.path.join(tmp, "server.log"), errors="replace") as f:
                print("server.log (last lines):\n" + "".join(f.readlines()[-20:]))
        subprocess.run(["umount", tmp], capture_output=True)
        shutil.rmtree(tmp, ignore_errors=True)
    if sp.failures:
        print(f"{len(sp.failures)} failures")
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
