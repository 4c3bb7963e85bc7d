#!/usr/bin/env python3
"""Restarts of the real bc-server (twin, virtual rig clock) keep what was committed and the
active gain set:
1. SIGTERM and restart: the stored active gain set is loaded into the loop (rig state names it) and
   a lift-up without gainset_id uses it.
2. kill -9 while that lift-up records: at restart the run is `aborted` with the cause in
   status_detail and a recovery event, its committed samples readable; the gain set is loaded again.
3. A model change the active gain set is unstable on, then a restart: the set is not loaded, the
   stored flag is cleared, and an event says which set, which model and why; a lift-up without
   gainset_id is refused naming that no gain set is loaded.
Python standard library only."""
import json
import os
import signal
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import test_process as sp  # noqa: E402  (Server, request, check)

OP, VIEW = sp.OP, sp.VIEW
check = sp.check


def req(method, path, body=None, token=OP):
    return sp.request(method, path, body, token=token)


state = sp.rig_state
wait_state = sp.wait_state


def active_ids():
    return [g["id"] for g in req("GET", "/api/gainsets?page_size=1000", token=VIEW)[1]["gainsets"] if g["active"]]


def checks(server, tmp):
    server.start()
    req("POST", "/api/control/take", {})
    st, gs, _, _ = req("POST", "/api/designs", {"method": "lqr", "m_n": 25e-6, "u_max_a": 2.0,
                                                "integral_weight": 1e6, "observer_factor": 4})
    check(st == 201, "LQR designed")
    gid = gs["id"]
    st, _, _, _ = req("POST", f"/api/gainsets/{gid}/activate", {})
    check(st == 200 and state()["active_gainset_id"] == gid, f"gain set {gid} active in the loop")

    # 1. SIGTERM
    check(server.stop() == 0, "SIGTERM: clean exit")
    server.start()
    s = state()
    check(active_ids() == [gid], f"after SIGTERM the store still marks {gid} active ({active_ids()})")
    check(s["active_gainset_id"] == gid,
          f"after SIGTERM the loop has the stored active gain set ({s['active_gainset_id']})")
    req("POST", "/api/control/take", {})
    st, lift, _, _ = req("POST", "/api/rig/liftup", {"profile": "ramp", "ramp_s": 0.2})
    check(st == 202 and lift.get("gainset_id") == gid, f"lift-up without gainset_id uses it ({st} {lift})")
    if st != 202:  # go on with the gain set named, so the kill -9 checks still run
        st, lift, _, _ = req("POST", "/api/rig/liftup", {"gainset_id": gid, "profile": "ramp", "ramp_s": 0.2})
    s = wait_state({"levitating", "tripped"})
    check(s["state"] == "levitating", f"levitating ({s['state']})")

    # 2. kill -9 while recording
    run_id = (lift or {}).get("run_id")
    deadline = time.time() + 30
    while run_id and time.time() < deadline and req("GET", f"/api/runs/{run_id}", token=VIEW)[1]["chunk_count"] < 3:
        time.sleep(0.1)
    server.stop(signal.SIGKILL)
    server.start()
    if run_id:
        run = req("GET", f"/api/runs/{run_id}", token=VIEW)[1]
        check(run["status"] == "aborted" and "server stopped" in (run["status_detail"] or ""),
              f"the run recording at kill -9 is aborted with its cause ({run['status']}: {run['status_detail']})")
        check(run["sample_count"] >= 3 * 2000, f"its committed samples survived ({run['sample_count']})")
        st, smp, _, _ = req("GET", f"/api/runs/{run_id}/samples?channels=y_d_m&max_points=2000", token=VIEW)
        check(st == 200 and smp["samples_in_range"] == run["sample_count"], "and are readable")
        rec = [e for e in req("GET", "/api/events?kind=recovery&page_size=50", token=VIEW)[1]["events"]
               if e.get("run_id") == run_id]
        check(len(rec) == 1, f"one recovery event names the run ({len(rec)})")
    s = state()
    check(s["state"] == "landed" and s["active_gainset_id"] == gid,
          f"after kill -9 the rig starts landed with gain set {gid} loaded ({s['state']}, {s['active_gainset_id']})")

    # 3. a model the active gain set is unstable on
    req("POST", "/api/control/take", {})
    model = req("GET", "/api/model", token=VIEW)[1]
    params = json.loads(json.dumps(model["parameters"]))
    params["current_stiffness_n_per_a"]["value"] *= 0.3  # 30 % of the force per ampere: closed-loop spectral radius 1.005
    st, m2, _, _ = req("PUT", "/api/model", params)
    check(st == 201, f"model changed ({st})")
    st, p, _, _ = req("POST", f"/api/gainsets/{gid}/activate", {})
    check(st == 422, f"the gain set is unstable on the new model (activate → {st})")
    check(server.stop() == 0, "SIGTERM: clean exit")
    server.start()
    s = state()
    check(s["active_gainset_id"] is None, f"an unstable stored gain set is not loaded ({s['active_gainset_id']})")
    check(active_ids() == [], f"and its stored active flag is cleared ({active_ids()})")
    events = req("GET", "/api/events?kind=gain_set&page_size=50", token=VIEW)[1]["events"]
    said = [e for e in events if e["details"].get("gain_set_id") == gid and "unstable" in json.dumps(e["details"])]
    check(len(said) == 1 and said[0]["details"].get("model_id") == m2.get("id"),
          f"an event names the gain set, the model and why ({[e['details'] for e in events[:3]]})")
    req("POST", "/api/control/take", {})
    st, p, _, _ = req("POST", "/api/rig/liftup", {})
    check(st == 409 and "no gain set" in (p or {}).get("detail", ""), f"lift-up without a gain set refused ({st} {p})")
    check(server.stop() == 0, "SIGTERM: clean exit")


def main():
    return sp.run_server_test(sp.parse_server_args(), "bc-restart-", checks)


if __name__ == "__main__":
    sys.exit(main())
