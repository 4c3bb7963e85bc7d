#!/usr/bin/env python3
"""POST /api/rig/rotate with `revolutions` against the real bc-server process on the twin (virtual
rig clock): refused values (wrong type 400, out of range 422, too many turns for the speed 422, unknown
field 400) each name the field and change nothing (no run, no command, rotor still levitating); a
rotation of 5 turns at 300 r/min stores a completed run whose metrics and config say 5 turns and whose
samples cover 5 turns (angle and sample count). Python standard library only."""
import json
import math
import os
import shutil
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import test_process as sp  # noqa: E402  (Server, request helpers)
from test_identification_api import levitate_twin, req, wait_state  # noqa: E402  (operator request, lift, rig-state wait)

OP, VIEW = sp.OP, sp.VIEW
check = sp.check


wait_run = sp.wait_run


def what_must_not_change():
    """Rig state, rotation runs and commands sent to the loop (the lift-up's touchdown capture may
    still be stored meanwhile: it is not ours to count)."""
    state = req("GET", "/api/rig/state", token=VIEW)[1]
    runs = req("GET", "/api/runs?kind=rotation&page_size=1000", token=VIEW)[1]["runs"]
    commands = req("GET", "/api/events?kind=command&page_size=1000", token=VIEW)[1]["events"]
    return {"state": state["state"], "rotation_runs": sorted(r["id"] for r in runs), "commands": len(commands)}


def run_checks():
    st, _, _, _ = req("POST", "/api/control/take", {})
    check(st == 200, "control taken")
    if levitate_twin() is None:
        return

    # refused: each names `revolutions` (or the unknown field) and changes nothing
    before = what_must_not_change()
    bad = [({"speed_rpm": 300, "revolutions": "five"}, 400, "revolutions"),
           ({"speed_rpm": 300, "revolutions": 5.5}, 400, "revolutions"),
           ({"speed_rpm": 300, "revolutions": True}, 400, "revolutions"),
           ({"speed_rpm": 300, "revolutions": [5]}, 400, "revolutions"),
           ({"speed_rpm": 300, "revolutions": 0}, 422, "revolutions"),
           ({"speed_rpm": 300, "revolutions": -3}, 422, "revolutions"),
           ({"speed_rpm": 3000, "revolutions": 1001}, 422, "revolutions"),
           # at 10 r/min 21 turns are 126 s of recording, above the 120 s bound (20 turns fit)
           ({"speed_rpm": 10, "revolutions": 21}, 422, "revolutions"),
           # the default 20 turns at 5 r/min would record for 240 s
           ({"speed_rpm": 5}, 422, "revolutions"),
           ({"speed_rpm": 300, "revolutions": 5, "turns": 5}, 400, "turns")]
    for body, status, field in bad:
        st, p, _, _ = req("POST", "/api/rig/rotate", body)
        check(st == status and isinstance(p, dict) and p.get("field") == field,
              f"rotate {json.dumps(body)} -> {status} naming {field} (got {st} {p and p.get('field')}: {p and p.get('detail')})")
    time.sleep(0.3)
    after = what_must_not_change()
    check(after == before, f"refused rotate requests changed nothing ({before} -> {after})")

    # 5 turns at 300 r/min: 1 s of recording once settled
    st, rot, _, _ = req("POST", "/api/rig/rotate", {"speed_rpm": 300, "revolutions": 5})
    check(st == 202 and rot.get("run_id") and rot.get("revolutions") == 5, f"rotate 300 r/min, 5 turns: 202 ({st} {rot})")
    if st != 202:
        return
    run = wait_run(rot["run_id"])
    m = run.get("metrics") or {}
    check(run["status"] == "completed", f"rotation run completed ({run['status']} {run.get('status_detail')})")
    check(run["config"].get("revolutions") == 5 and run["config"].get("record_timeout_s", 0) > 1.0,
          f"run config holds the turns and the recording timeout ({run['config']})")
    # The run ends at the first sample past 5 turns. On a loaded machine the pump may drop samples
    # (cycles_missed), and the run then ends at the first sample after the gap: more than 5 turns.
    missed = m.get("cycles_missed", 0)
    turns_ok = m.get("revolutions_recorded") == 5 and 5.0 <= m.get("revolutions", 0) < 5.01 if missed == 0 else \
        m.get("revolutions_recorded", 0) >= 5 and m.get("revolutions", 0) >= 5.0
    check(m.get("revolutions_requested") == 5 and turns_ok,
          f"metrics: 5 turns requested and recorded ({m.get('revolutions_requested')}, {m.get('revolutions_recorded')}, "
          f"{m.get('revolutions')}; {missed} cycles missed)")
    # the turns at the measured speed, at the run's sample rate: stored samples plus the loop cycles
    # whose samples the pump dropped (telemetry ring full when the machine is loaded)
    if m.get("measured_speed_rpm"):
        expected = m["revolutions"] * 60.0 / m["measured_speed_rpm"] * run["sample_rate_hz"]
        covered = m["samples"] + missed
        check(abs(covered - expected) < 0.01 * expected and run["sample_count"] == m["samples"],
              f"samples cover the turns ({m['samples']} stored + {missed} missed, {expected:.0f} expected, "
              f"{run['sample_count']} in the run)")
        st, ans, _, _ = req("GET", f"/api/runs/{rot['run_id']}/samples?channels=rotor_angle_rad&max_points=100000", token=VIEW)
        if m["cycles_missed"]:
            print(f"  {m['cycles_missed']} cycles missed: the stored angle has gaps, not summed")
        elif st == 200 and not ans.get("decimated"):
            angle = ans["values"][0]
            turned = sum(abs(math.remainder(b - a, 2 * math.pi)) for a, b in zip(angle, angle[1:])) / (2 * math.pi)
            check(4.99 < turned < 5.01, f"the stored rotor angle advances 5 turns ({turned:.4f})")
        else:
            check(st == 200, f"rotation samples readable ({st})")
    st, stop, _, _ = req("POST", "/api/rig/rotate", {"speed_rpm": 0, "revolutions": 5})
    check(st == 202 and stop.get("run_id") is None, "rotation stopped (revolutions ignored when stopping)")
    check(wait_state({"levitating"}, 10)["state"] == "levitating", "levitating again after the rotation")


def main():
    args = sp.parse_server_args()
    tmp = tempfile.mkdtemp(prefix="bc-rotation-test-")
    server = sp.configured_server(args, tmp)
    t0 = time.time()
    server.start()
    try:
        run_checks()
        check(server.stop() == 0, "SIGTERM: clean exit")
    finally:
        if server.proc.poll() is None:
            server.proc.kill()
    print(f"rotation revolutions test: {time.time() - t0:.1f} s")
    if sp.failures:
        print(f"{len(sp.failures)} failures; server log in {tmp}")
        return 1
    shutil.rmtree(tmp, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
