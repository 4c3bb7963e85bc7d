#!/usr/bin/env python3
"""The database's disk fills up while a lift-up records at full rate (bc-server on the twin, virtual
rig clock, database on a 24 MiB tmpfs the test mounts). Nothing may crash and the rotor must stay
up; the failure must be visible: /api/health "degraded" with the storage error, the rig state's
recorder counting failed writes; a request that needs storage is stored if a small row still fits,
else answered 503 naming the cause ("database or disk is full", not SQLite's clean-up error; the
unit test Writer.FullDatabaseTellsEveryTaskOfTheBatchTheCause pins that case). Landing still works. Needs root (mount);
without it the test says so and is skipped (exit 77; a failure under BC_REQUIRE_ALL_TESTS=1). Python standard library only."""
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


def main():
    args = sp.parse_server_args()
    tmp = tempfile.mkdtemp(prefix="bc-storage-full-")
    mounted = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=24m", "tmpfs", tmp],
                             capture_output=True, text=True)
    if mounted.returncode != 0:
        shutil.rmtree(tmp, ignore_errors=True)
        return sp.skip(f"cannot mount a small tmpfs here ({mounted.stderr.strip()})")
    server = None
    try:
        server = sp.configured_server(args, tmp)
        # The disk itself fills: no budget or floor stops the recording first (on a 24 MiB file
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
        st, lift, _, _ = req("POST", "/api/rig/liftup", {"gainset_id": gs["id"], "profile": "ramp", "ramp_s": 0.2})
        check(st == 202, "lift-up accepted (it records every sample)")
        # 20 kHz of 28 channels fills 24 MiB within seconds of rig time
        degraded = wait_for(lambda: (lambda h: h if h["status"] == "degraded" else None)(req("GET", "/api/health", token=None)[1]), 60)
        check(bool(degraded), "health turns degraded when background writes fail")
        if degraded:
            err = degraded["storage"]["last_error"] or ""
            check(degraded["storage"]["write_failures"] > 0 and "full" in err and degraded["storage"]["last_error_time"],
                  f"health names the storage error: {err[:120]}")
        state = req("GET", "/api/rig/state", token=VIEW)[1]
        check(state["state"] == "levitating", f"the rotor stays up ({state['state']})")
        check(state["recorder"]["storage_write_failures"] > 0 and "full" in (state["recorder"]["storage_last_error"] or ""),
              f"rig state: recorder counts the failed writes ({state['recorder'].get('storage_write_failures')})")
        # A small row may still fit in pages the rolled-back chunks left free (201); if it does not,
        # the answer is 503 naming the cause, never SQLite's clean-up error or a 500.
        st, p, _, _ = req("POST", "/api/designs", {"method": "lqr", "m_n": 25e-6, "u_max_a": 2.0, "integral_weight": 1e6})
        detail = (p or {}).get("detail", "")
        check(st == 201 or (st == 503 and "full" in detail and "savepoint" not in detail),
              f"a request needing storage: stored, or 503 naming the cause ({st} {detail[:120]})")
        st, _, _, _ = req("POST", "/api/rig/land", {})
        landed = wait_for(lambda: (lambda s: s if s["state"] == "landed" else None)(req("GET", "/api/rig/state", token=VIEW)[1]), 30)
        check(st in (200, 202) and bool(landed), f"landing still works ({st})")
        check(server.stop() == 0, "SIGTERM with a full disk: clean exit")
    finally:
        if server and server.proc and server.proc.poll() is None:
            server.proc.kill()
            server.proc.wait()
        subprocess.run(["umount", tmp], capture_output=True)
        shutil.rmtree(tmp, ignore_errors=True)
    if sp.failures:
        print(f"{len(sp.failures)} failures")
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
