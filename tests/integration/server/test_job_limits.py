#!/usr/bin/env python3
"""Jobs (designs, step IV simulations) are served in bounded time, can be cancelled and have a time
limit (the real bc-server on the twin; server.json `job_time_limit_s` set small for the limit case).

1. A model whose sample time a simulation cannot serve in bounded time (1e-7 s: 5e7 cycles for a
   5 s step IV) is refused 422 naming sample_time_s; the documented lower bound is accepted and its
   design + longest simulation complete.
2. DELETE /api/jobs/{id} cancels a running simulation: its request answers a problem naming the
   cancellation, no run is stored, the job reads `cancelled`, and a design queued behind it runs.
3. A simulation longer than the job time limit answers 504 naming the limit, stores nothing, and
   the job reads `failed` with that reason.
Python standard library only."""
import json
import os
import sys
import threading
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import test_process as sp  # noqa: E402  (Server, request, check)

OP, VIEW = sp.OP, sp.VIEW
check = sp.check


def req(method, path, body=None, token=OP):
    return sp.request(method, path, body, token=token)


LQR = {"method": "lqr", "m_n": 25e-6, "u_max_a": 2.0, "integral_weight": 1e6, "observer_factor": 4}


def runs_of(kind):
    return sorted(r["id"] for r in req("GET", "/api/runs?page_size=1000", token=VIEW)[1]["runs"] if r["kind"] == kind)


def running_job(kind_part, timeout_s=30):
    deadline = time.time() + timeout_s
    while time.time() < deadline:
        for j in req("GET", "/api/jobs", token=VIEW)[1]["jobs"]:
            if kind_part in j["kind"] and j["status"] == "running":
                return j
        time.sleep(0.02)
    return None


def in_thread(fn):
    out = {}
    t = threading.Thread(target=lambda: out.setdefault("r", fn()))
    t.start()
    return t, out


def model_range_checks():
    model = req("GET", "/api/model", token=VIEW)[1]
    params = json.loads(json.dumps(model["parameters"]))
    params["sample_time_s"]["value"] = 1e-7
    st, p, _, _ = req("PUT", "/api/model", params)
    check(st == 422 and p.get("field") == "sample_time_s",
          f"sample_time_s = 1e-7 refused naming the field ({st} {(p or {}).get('field')} {(p or {}).get('detail')})")
    lower = p.get("detail", "")
    print(f"     {lower}")
    return model


def limits_for_sample_time(model, sample_time_s):
    params = json.loads(json.dumps(model["parameters"]))
    params["sample_time_s"]["value"] = sample_time_s
    st, m, _, _ = req("PUT", "/api/model", params)
    check(st == 201, f"sample_time_s = {sample_time_s} accepted ({st} {(m or {}).get('detail')})")
    st, gs, _, _ = req("POST", "/api/designs", LQR)
    check(st == 201, f"design at T_s = {sample_time_s} ({st} {(gs or {}).get('detail')})")
    if st != 201:
        return None
    t0 = time.time()
    st, sim, _, _ = req("POST", "/api/simulations/liftup", {"gainset_id": gs["id"], "duration_s": 5.0})
    check(st == 201, f"the longest step IV (5 s) at T_s = {sample_time_s} completes ({st}, {time.time() - t0:.1f} s wall)")
    return gs["id"]


def cancel_checks(gs_id):
    before = runs_of("liftup_sim")
    sim_thread, sim = in_thread(lambda: req("POST", "/api/simulations/liftup", {"gainset_id": gs_id, "duration_s": 5.0}))
    job = running_job("/api/simulations")
    check(job is not None, "the simulation runs as a job")
    design_thread, design = in_thread(lambda: req("POST", "/api/designs", LQR))
    if job:
        st, p, _, _ = req("DELETE", f"/api/jobs/{job['id']}")
        check(st == 200 and p.get("status") in ("cancelled", "cancelling"), f"DELETE /api/jobs/{job['id']} ({st} {p})")
    sim_thread.join(120)
    design_thread.join(120)
    st, p = sim["r"][0], sim["r"][1]
    check(st == 409 and "cancel" in (p or {}).get("detail", ""), f"the cancelled simulation answers why ({st} {p})")
    check(runs_of("liftup_sim") == before, "a cancelled simulation stores no run")
    if job:
        j = req("GET", f"/api/jobs/{job['id']}", token=VIEW)[1]
        check(j["status"] == "cancelled", f"the job reads cancelled ({j})")
    check(design["r"][0] == 201, f"the design queued behind it ran ({design['r'][0]})")
    st, p, _, _ = req("DELETE", "/api/jobs/999999")
    check(st == 404, f"cancelling an unknown job → 404 ({st})")


def time_limit_checks(args, tmp, gs_id_hint):
    """A server with job_time_limit_s = 0.1 (the lowest allowed): the 5 s simulation, about 1 s of
    work on the 2-core VM, exceeds it several times over whatever the load; the LQR design (10 ms)
    fits under it."""
    server = sp.configured_server(args, tmp)
    cfg_path = os.path.join(tmp, "server.json")
    cfg = json.load(open(cfg_path))
    cfg["job_time_limit_s"] = 0.1
    json.dump(cfg, open(cfg_path, "w"))
    server.start()
    try:
        req("POST", "/api/control/take", {})
        st, gs, _, _ = req("POST", "/api/designs", LQR)
        before = runs_of("liftup_sim")
        t0 = time.time()
        st, p, _, _ = req("POST", "/api/simulations/liftup", {"gainset_id": gs["id"], "duration_s": 5.0})
        took = time.time() - t0
        check(st == 504 and "time limit" in (p or {}).get("detail", ""),
              f"a job over its time limit answers 504 naming it ({st} {(p or {}).get('detail')}, {took:.1f} s)")
        check(runs_of("liftup_sim") == before, "and stores nothing")
        jobs = [j for j in req("GET", "/api/jobs", token=VIEW)[1]["jobs"] if "/api/simulations" in j["kind"]]
        check(jobs and jobs[-1]["status"] == "failed" and "time limit" in jobs[-1].get("detail", ""),
              f"the job reads failed with the limit ({jobs[-1] if jobs else None})")
        check(server.stop() == 0, "SIGTERM: clean exit")
    finally:
        if server.proc and server.proc.poll() is None:
            server.proc.kill()
            server.proc.wait()


def checks(server, tmp, args):
    server.start()
    req("POST", "/api/control/take", {})
    model = model_range_checks()
    gs_id = limits_for_sample_time(model, 1e-5)
    if gs_id:
        cancel_checks(gs_id)
    check(server.stop() == 0, "SIGTERM: clean exit")
    time_limit_checks(args, tmp, gs_id)


def main():
    args = sp.parse_server_args()
    return sp.run_server_test(args, "bc-job-limits-", lambda server, tmp: checks(server, tmp, args))


if __name__ == "__main__":
    sys.exit(main())
