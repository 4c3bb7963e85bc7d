#!/usr/bin/env python3
"""Storage soak on the twin in virtual time: bc-server with a small storage budget records more
than three times the budget through repeated lift-ups and identifications, and
  - the evictable samples never exceed the budget plus one chunk (the store's own count, and
    SQLite's pages of the sample tables counted independently with dbstat);
  - nothing pinned or permanent is lost: the pinned run keeps every sample and exports them, every
    run keeps its record and metrics, every identification its FRF points, every eviction its event;
  - every evicted run still plots from its summary (GET /samples: source "summary", buckets that
    cover the whole run);
  - PRAGMA integrity_check stays ok;
  - the API and the OpenAPI document show budget, use, pins and evictions.
Python standard library only."""
import argparse
import json
import os
import shutil
import sqlite3
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import test_process as sp  # noqa: E402  (Server, request, check)

check = sp.check
# Several cycles' worth (one records 3-9 MB: the twin runs ahead of the test's polling in virtual
# time), so that eviction, not the "cannot fit" path, keeps the store within it.
BUDGET = 25_000_000
# A chunk of 100 ms of 26 channels: at most its plain float32 size plus the page overhead.
ONE_CHUNK = 26 * 2000 * 4 + 8192


def req(method, path, body=None, token=sp.OP):
    return sp.request(method, path, body, token=token)


def wait(pred, timeout_s, what):
    value = sp.wait_until(pred, timeout_s)
    check(value is not None, "waited for " + what)
    return value


def rig_state():
    return req("GET", "/api/rig/state", token=sp.VIEW)[1]


def hold(seconds):
    start = rig_state()["time_s"]
    wait(lambda: rig_state()["time_s"] - start >= seconds, 300, f"{seconds} s of rig time")


def sample_pages(db_path):
    """SQLite's own count of the pages of the evictable sample rows (chunks, decimated buckets)."""
    con = sqlite3.connect(f"file:{db_path}?mode=ro", uri=True)
    try:
        chunks = con.execute("SELECT COALESCE(SUM(pgsize), 0) FROM dbstat WHERE name IN "
                             "('sample_chunks', 'sqlite_autoindex_sample_chunks_1', 'sample_chunks_time')").fetchone()[0]
        integrity = con.execute("PRAGMA integrity_check").fetchone()[0]
        return chunks, integrity
    finally:
        con.close()


def main():
    args = sp.parse_server_args()
    tmp = tempfile.mkdtemp(prefix="bc_soak_")
    try:
        server = sp.configured_server(args, tmp, control_lease_s=600)
        cfg_path = os.path.join(tmp, "server.json")
        with open(cfg_path) as f:
            cfg = json.load(f)
        cfg["storage"] = {"budget_bytes": BUDGET, "free_floor_bytes": 0}
        with open(cfg_path, "w") as f:
            json.dump(cfg, f)
        server.start()
        try:
            soak(os.path.join(tmp, "bc.sqlite"))
        finally:
            server.stop()
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    print(f"{len(sp.failures)} failure(s)")
    return 1 if sp.failures else 0


def soak(db_path):
    spec = req("GET", "/api/openapi.json", token=None)[1]
    for path, method in (("/api/storage", "get"), ("/api/runs/{id}/pin", "post"), ("/api/runs/{id}/pin", "delete")):
        check(method in spec["paths"].get(path, {}), f"OpenAPI documents {method.upper()} {path}")
    st, status, _, _ = req("GET", "/api/storage", token=sp.VIEW)
    check(st == 200 and status["budget_bytes"] == BUDGET, f"GET /api/storage shows the configured budget ({status})")

    req("POST", "/api/control/take", {})
    st, gs, _, _ = req("POST", "/api/designs", {"method": "lqr", "m_n": 25e-6, "u_max_a": 2.0,
                                               "integral_weight": 1e6, "observer_factor": 4})
    check(st == 201 and gs["stable"], "LQR designed")
    req("POST", f"/api/gainsets/{gs['id']}/activate", {})
    plan = {"method": "stepped_sine", "inputs": ["x_D"], "f_min_hz": 20, "f_max_hz": 200, "points": 3}
    pinned = None
    identifications = {}
    max_used = 0
    max_pages = 0
    cycle = 0
    recorded = 0
    while recorded <= 3 * BUDGET and cycle < 30:
        cycle += 1
        st, lift, _, _ = req("POST", "/api/rig/liftup", {"gainset_id": gs["id"], "profile": "ramp", "ramp_s": 0.2})
        check(st == 202, f"cycle {cycle}: lift-up accepted ({st} {lift if st != 202 else ''})")
        if st != 202:
            return
        if wait(lambda: rig_state()["state"] == "levitating", 60, "levitating") is None:
            return
        hold(1.0)
        st, ident, _, _ = req("POST", "/api/identifications", plan)
        check(st == 202, f"cycle {cycle}: identification accepted ({st} {ident})")
        final = wait(lambda: (lambda p: p if p["status"] != "running" else None)(
            req("GET", f"/api/identifications/{ident['run_id']}", token=sp.VIEW)[1]), 300, "identification")
        check(final and final["status"] == "completed", f"cycle {cycle}: identification completed")
        identifications[ident["run_id"]] = len(req("GET", f"/api/runs/{ident['run_id']}/frf", token=sp.VIEW)[1]["points"])
        req("POST", "/api/rig/land", {})
        wait(lambda: rig_state()["state"] in ("idle", "landed"), 60, "landed")
        # The recording closes just after the landed state is reported; the next lift-up waits for it.
        wait(lambda: req("GET", f"/api/runs/{lift['run_id']}", token=sp.VIEW)[1]["status"] != "running", 60,
             f"run {lift['run_id']} to end")
        check(rig_state()["state"] != "tripped", f"cycle {cycle}: the rotor was never dropped")
        if pinned is None:
            st, run, _, _ = req("POST", f"/api/runs/{lift['run_id']}/pin", {})
            check(st == 200 and run["pinned"], f"pinned the first lift-up run ({st} {run if st != 200 else ''})")
            if st != 200:
                return
            pinned = lift["run_id"]
            pinned_samples = run["sample_count"]
        st, status, _, _ = req("GET", "/api/storage", token=sp.VIEW)
        pages, integrity = sample_pages(db_path)
        max_used = max(max_used, status["used_bytes"])
        max_pages = max(max_pages, pages)
        recorded = status["used_bytes"] + status["evicted_bytes"]
        print(f"   cycle {cycle}: used {status['used_bytes']} B (pages {pages}), evicted {status['evicted_runs']} runs "
              f"{status['evicted_bytes']} B, recorded {recorded} B")
        check(status["used_bytes"] <= BUDGET + ONE_CHUNK, f"cycle {cycle}: used {status['used_bytes']} <= budget + one chunk")
        check(pages <= BUDGET + ONE_CHUNK, f"cycle {cycle}: SQLite's sample pages {pages} <= budget + one chunk")
        check(integrity == "ok", f"cycle {cycle}: integrity_check {integrity}")
    check(recorded > 3 * BUDGET, f"recorded {recorded} B > 3 x budget {BUDGET} B in {cycle} cycles")

    # The last landing's touchdown capture is stored (and may evict) just after the landed state:
    # read runs and events once the storage counters stand still.
    settled = [None]

    def still():
        status = req("GET", "/api/storage", token=sp.VIEW)[1]
        now = {k: status[k] for k in ("used_bytes", "pinned_bytes", "evicted_runs", "evicted_bytes", "summary_bytes")}
        same = now == settled[0]
        settled[0] = now
        return same
    wait(lambda: still() or time.sleep(0.5), 30, "the storage counters to settle")
    runs = req("GET", "/api/runs?page_size=1000", token=sp.VIEW)[1]["runs"]
    events = req("GET", "/api/events?kind=storage&page_size=1000", token=sp.VIEW)[1]["events"]
    evicted_events = {e["run_id"] for e in events if e["details"].get("action") == "samples_evicted"}
    # A trip/touchdown capture that could not fit is stored as its summary without an eviction
    # (docs/storage.md); the evicted runs are those whose storage says so.
    evicted = [r for r in runs if r["samples"] == "summary" and "evicted" in r.get("storage", {})]
    check(len(evicted) >= 2, f"{len(evicted)} runs evicted")
    check({r["id"] for r in evicted} == evicted_events, "every evicted run has its eviction event, naming it "
          f"({sorted(r['id'] for r in evicted)} vs {sorted(evicted_events)})")
    for r in evicted:
        st, s, _, _ = req("GET", f"/api/runs/{r['id']}/samples?max_points=2000&channels=x_d_m", token=sp.VIEW)
        ok = st == 200 and s.get("source") == "summary" and s["decimated"] and len(s["t_s"]) > 0
        check(ok, f"evicted run {r['id']} ({r['kind']}) plots from its summary ({st}, {len(s.get('t_s', []))} buckets)")
        if ok:
            covered = sum(s["bucket_count"])
            check(covered == r["storage"]["evicted"]["samples"],
                  f"run {r['id']}: its summary covers all {r['storage']['evicted']['samples']} samples ({covered})")
        # A lift-up run's metrics come from the recorder; a capture (trip, touchdown) has none.
        check((r["metrics"] != {} or r["kind"] in ("trip", "touchdown")) and r["sample_count"] == 0
              and r["sample_bytes"] == 0,
              f"run {r['id']} ({r['kind']}) keeps its metrics, and no full-rate samples "
              f"({len(r['metrics'])} metrics, {r['sample_count']} samples, {r['sample_bytes']} B)")
        st, _, _, _ = req("GET", f"/api/runs/{r['id']}/export?format=csv", token=sp.VIEW)
        check(st == 409, f"evicted run {r['id']}: CSV export is a 409 that says why ({st})")
    st, run, _, _ = req("GET", f"/api/runs/{pinned}", token=sp.VIEW)
    check(run["samples"] == "full" and run["pinned"] and run["sample_count"] == pinned_samples,
          f"the pinned run kept all {pinned_samples} samples ({run['samples']}, {run['sample_count']})")
    st, csv, _, _ = req("GET", f"/api/runs/{pinned}/export?format=csv", token=sp.VIEW)
    check(st == 200, f"the pinned run exports ({st})")
    for rid, n in identifications.items():
        got = len(req("GET", f"/api/runs/{rid}/frf", token=sp.VIEW)[1]["points"])
        check(got == n and n > 0, f"identification {rid} keeps its {n} FRF points ({got})")
    cannot_fit(gs["id"])
    st, run, _, _ = req("DELETE", f"/api/runs/{pinned}/pin")
    check(st == 200 and not run["pinned"], "unpinned")
    print(f"   max used {max_used} B, max SQLite sample pages {max_pages} B, budget {BUDGET} B")


def cannot_fit(gainset_id):
    """Every run with samples pinned, nothing is evictable: the next recording ends at the budget,
    visibly, and the rotor stays up."""
    for r in req("GET", "/api/runs?page_size=1000", token=sp.VIEW)[1]["runs"]:
        if r["samples"] == "full" and r["sample_bytes"] > 0 and not r["pinned"]:
            check(req("POST", f"/api/runs/{r['id']}/pin", {})[0] == 200, f"pinned run {r['id']}")
    st, lift, _, _ = req("POST", "/api/rig/liftup", {"gainset_id": gainset_id, "profile": "ramp", "ramp_s": 0.2})
    check(st == 202, f"a lift-up with nothing left to evict is accepted ({st})")
    if st != 202:
        return
    health = wait(lambda: (lambda h: h if (h["storage"]["recording_stopped"] or {}).get("run_id") == lift["run_id"]
                           else None)(req("GET", "/api/health", token=None)[1]), 120,
                  f"the recording of run {lift['run_id']} to stop at the budget")
    state = rig_state()
    if health:
        stopped = health["storage"]["recording_stopped"]
        check(health["status"] == "degraded" and stopped["run_id"] == lift["run_id"] and "budget" in stopped["reason"],
              f"health: degraded, the recording of run {lift['run_id']} stopped at the budget ({stopped})")
    check(state["state"] == "levitating" and state["recording_run_id"] == lift["run_id"]
          and "budget" in (state["recorder"]["recording_stopped"] or ""),
          f"rig state: still levitating, the recorder says why its samples stopped ({state['recorder']})")
    status = req("GET", "/api/storage", token=sp.VIEW)[1]
    check(status["used_bytes"] <= BUDGET + ONE_CHUNK, f"still within budget + one chunk ({status['used_bytes']})")
    req("POST", "/api/rig/land", {})
    wait(lambda: req("GET", f"/api/runs/{lift['run_id']}", token=sp.VIEW)[1]["status"] != "running", 60, "the run to end")
    run = req("GET", f"/api/runs/{lift['run_id']}", token=sp.VIEW)[1]
    # How many samples still fit depends on how full the earlier cycles left the budget (in the
    # clean-clone CI run: none), so only that the run completed and says where its samples end.
    check(run["status"] == "completed" and "recording_stopped" in run["storage"],
          f"the run completed, kept the samples that fitted ({run['sample_count']}) and says where they end")


if __name__ == "__main__":
    sys.exit(main())
