#!/usr/bin/env python3
"""SIGKILL of the real bc-server (twin, virtual rig clock) in each rig state of the fault matrix
(docs/faults.md, row "server killed (SIGKILL) while recording"): landed, lifting, levitating,
rotating and identifying, each while a run records (landed: right after a run was completed).

For every kill:
- what was committed before it (read from the live database over a read-only connection) is in
  the database after it: every model, gain set and event, every finished run unchanged, every
  sample chunk of the run that was recording; PRAGMA integrity_check is "ok" on a copy taken
  before the restart;
- at restart every run that was recording is `aborted`, its status_detail names the cause ("the
  server stopped") and one recovery event names it; its committed samples are readable;
- the rig starts landed with the active gain set loaded, and a lift-up works at once (the
  recovery: start the server again, nothing else).

The rotor goes with the process on the twin (the plant is a thread of it); on EtherCAT the drives'
SM watchdog takes them to safe outputs (docs/faults.md). Python standard library only."""
import os
import shutil
import signal
import sqlite3
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import test_process as sp  # noqa: E402  (Server, request, check)

OP, VIEW = sp.OP, sp.VIEW
check = sp.check


def req(method, path, body=None, token=OP):
    return sp.request(method, path, body, token=token)


def committed(db_path):
    """What the database holds, over a read-only connection (the live server's writer may be busy:
    the read is one snapshot of what was committed)."""
    conn = sqlite3.connect(f"file:{db_path}?mode=ro", uri=True, timeout=30)
    try:
        conn.execute("BEGIN")
        snap = {
            "models": {r[0] for r in conn.execute("SELECT id FROM models")},
            "gain_sets": {r[0] for r in conn.execute("SELECT id FROM gain_sets")},
            "events": {r[0]: (r[1], r[2]) for r in conn.execute("SELECT id, kind, details_json FROM events")},
            "runs": {r[0]: {"kind": r[1], "status": r[2], "detail": r[3], "metrics": r[4]}
                     for r in conn.execute("SELECT id, kind, status, status_detail, metrics_json FROM runs")},
            "chunks": {r[0]: (r[1], r[2]) for r in conn.execute(
                "SELECT run_id, COUNT(*), COALESCE(SUM(sample_count), 0) FROM sample_chunks GROUP BY run_id")},
        }
        conn.execute("COMMIT")
        return snap
    finally:
        conn.close()


def integrity_of_copy(tmp, db_path):
    """PRAGMA integrity_check on a copy of the killed server's files (database, WAL, shm), so the
    server's own start-up is what recovers the real ones."""
    side = os.path.join(tmp, "copy")
    shutil.rmtree(side, ignore_errors=True)
    os.makedirs(side)
    for suffix in ("", "-wal", "-shm"):
        if os.path.exists(db_path + suffix):
            shutil.copy2(db_path + suffix, os.path.join(side, "bc.sqlite" + suffix))
    conn = sqlite3.connect(os.path.join(side, "bc.sqlite"))
    try:
        return conn.execute("PRAGMA integrity_check").fetchall(), committed(os.path.join(side, "bc.sqlite"))
    finally:
        conn.close()


def contains(after, before, recording):
    """The committed data of `before` is in `after`; returns the list of what is missing."""
    missing = []
    for table in ("models", "gain_sets"):
        lost = before[table] - after[table]
        if lost:
            missing.append(f"{table} {sorted(lost)}")
    lost = [e for e in before["events"] if after["events"].get(e) != before["events"][e]]
    if lost:
        missing.append(f"events {lost[:5]}")
    for rid, run in before["runs"].items():
        now = after["runs"].get(rid)
        if now is None:
            missing.append(f"run {rid}")
        elif rid not in recording and now != run:
            missing.append(f"finished run {rid} changed: {run['status']} -> {now['status']}")
    for rid, (chunks, samples) in before["chunks"].items():
        got = after["chunks"].get(rid, (0, 0))
        if got[0] < chunks or got[1] < samples:
            missing.append(f"chunks of run {rid}: {chunks}/{samples} before, {got[0]}/{got[1]} after")
    return missing


class Rig:
    def __init__(self, server, tmp):
        self.server, self.tmp = server, tmp
        self.db = os.path.join(tmp, "bc.sqlite")
        self.gid = None

    def start(self):
        self.server.start()
        req("POST", "/api/control/take", {})

    def lift(self, ramp_s=0.2, wait=("levitating",)):
        st, lift, _, _ = req("POST", "/api/rig/liftup", {"profile": "ramp", "ramp_s": ramp_s})
        check(st == 202 and lift.get("gainset_id") == self.gid, f"lift-up with the loaded gain set ({st} {lift})")
        if st != 202:
            return None
        s = sp.wait_state(set(wait) | {"tripped"})
        check(s["state"] in wait, f"rig {'/'.join(wait)} ({s['state']})")
        return lift["run_id"] if s["state"] in wait else None

    def wait_chunks(self, run_id, n, timeout_s=30, interval_s=0.05):
        """Until the run has n chunks committed (the kill then finds samples to keep)."""
        return sp.wait_until(lambda: req("GET", f"/api/runs/{run_id}", token=VIEW)[1]["chunk_count"] >= n, timeout_s,
                             interval_s)

    def kill(self, state_name, recording):
        """SIGKILL in `state_name` with the runs `recording` open; checks what survives and the restart."""
        s = sp.rig_state()
        check(s["state"] == state_name, f"[{state_name}] rig {state_name} just before the kill ({s['state']})")
        before = committed(self.db)
        for rid in recording:
            check(before["runs"].get(rid, {}).get("status") == "running", f"[{state_name}] run {rid} records at the kill")
        self.server.stop(signal.SIGKILL)
        integrity, copy = integrity_of_copy(self.tmp, self.db)
        check(integrity == [("ok",)], f"[{state_name}] PRAGMA integrity_check after the kill: {integrity[:3]}")
        missing = contains(copy, before, recording)
        check(not missing, f"[{state_name}] everything committed before the kill is in the killed server's files {missing}")

        t0 = time.time()
        self.start()
        print(f"  [{state_name}] restart after SIGKILL: healthy in {time.time() - t0:.1f} s")
        after = committed(self.db)
        missing = contains(after, before, recording)
        check(not missing, f"[{state_name}] and after the restart {missing}")
        recovery = [e for e in req("GET", "/api/events?kind=recovery&page_size=1000", token=VIEW)[1]["events"]]
        for rid in recording:
            run = req("GET", f"/api/runs/{rid}", token=VIEW)[1]
            check(run["status"] == "aborted" and "server stopped" in (run["status_detail"] or ""),
                  f"[{state_name}] run {rid} ({run['kind']}) aborted with its cause ({run['status']}: {run['status_detail']})")
            kept = before["chunks"].get(rid, (0, 0))[1]
            check(run["sample_count"] >= kept, f"[{state_name}] its {kept} committed samples kept ({run['sample_count']})")
            if run["sample_count"]:
                st, smp, _, _ = req("GET", f"/api/runs/{rid}/samples?channels=y_d_m&max_points=2000", token=VIEW)
                check(st == 200 and smp["samples_in_range"] == run["sample_count"],
                      f"[{state_name}] and readable ({st} {smp and smp.get('samples_in_range')})")
            mine = [e for e in recovery if e.get("run_id") == rid]
            check(len(mine) == 1 and mine[0]["details"].get("action") == "run_aborted",
                  f"[{state_name}] one recovery event names run {rid} ({len(mine)})")
        running = [r["id"] for r in req("GET", "/api/runs?status=running&page_size=1000", token=VIEW)[1]["runs"]]
        check(running == [], f"[{state_name}] no run left running after the restart ({running})")
        s = sp.rig_state()
        check(s["state"] == "landed" and s["active_gainset_id"] == self.gid,
              f"[{state_name}] the rig starts landed with gain set {self.gid} loaded ({s['state']}, {s['active_gainset_id']})")


MATRIX_ROW = "server killed (SIGKILL) while recording"
MATRIX_CELLS = {"landed": "nothing lost", "lifting": "run aborted", "levitating": "run aborted",
                "rotating": "run aborted", "identifying": "run aborted"}


def checks(server, tmp):
    row = sp.fault_row(server.repo, MATRIX_ROW)
    check(row == MATRIX_CELLS, f"docs/faults.md states what this test checks: '{MATRIX_ROW}' {row}")
    rig = Rig(server, tmp)
    rig.start()
    st, gs, _, _ = req("POST", "/api/designs", {"method": "lqr"})
    check(st == 201 and gs["stable"], "LQR designed")
    rig.gid = gs["id"]
    st, _, _, _ = req("POST", f"/api/gainsets/{rig.gid}/activate", {})
    check(st == 200, "gain set active")

    # landed: a lift-up run completed, nothing records
    run = rig.lift()
    if run:
        rig.wait_chunks(run, 2)
        req("POST", "/api/rig/land", {})
        check(sp.wait_state({"landed"})["state"] == "landed", "landed")
        done = sp.wait_run(run)
        check(done["status"] == "completed", f"lift-up run {run} completed ({done['status']})")
    rig.kill("landed", [])

    # lifting: the longest ramp (10 s of rig time; the unpaced virtual clock runs it in well under a
    # second of wall time), killed as soon as the run has a committed chunk; a lift-up that reached
    # levitating first is landed and tried again
    for attempt in range(3):
        st, lift, _, _ = req("POST", "/api/rig/liftup", {"profile": "ramp", "ramp_s": 10.0})
        check(st == 202, f"lift-up with a 10 s ramp ({st})")
        if st != 202:
            break
        rig.wait_chunks(lift["run_id"], 1, interval_s=0.002)
        if sp.rig_state()["state"] == "lifting" or attempt == 2:
            rig.kill("lifting", [lift["run_id"]])
            break
        print(f"  [lifting] levitating before the first chunk was seen (attempt {attempt + 1}): land, again")
        req("POST", "/api/rig/land", {})
        sp.wait_state({"landed"})
        sp.wait_run(lift["run_id"])

    # levitating: the lift-up run records
    run = rig.lift()
    if run:
        rig.wait_chunks(run, 3)
        rig.kill("levitating", [run])

    # rotating: the lift-up run and the rotation run record (40 turns at 300 r/min: 8 s of rig time)
    run = rig.lift()
    if run:
        st, rot, _, _ = req("POST", "/api/rig/rotate", {"speed_rpm": 300, "revolutions": 40})
        check(st == 202 and rot.get("run_id"), f"rotate 300 r/min ({st} {rot})")
        if st == 202:
            s = sp.wait_state({"rotating", "tripped"})
            sp.wait_until(lambda: committed(rig.db)["chunks"].get(rot["run_id"], (0, 0))[0] >= 1, 30)
            rig.kill("rotating", [run, rot["run_id"]])

    # identifying: the lift-up run and the identification run record
    run = rig.lift()
    if run:
        st, ident, _, _ = req("POST", "/api/identifications", {"method": "stepped_sine", "f_min_hz": 1,
                                                                 "f_max_hz": 750, "points": 40})
        check(st == 202, f"identification started ({st} {ident if st != 202 else ''})")
        if st == 202:
            rid = ident["run_id"]
            sp.wait_until(lambda: req("GET", f"/api/identifications/{rid}", token=VIEW)[1].get("records_published", 0) >= 2, 30)
            rig.kill("identifying", [run, rid])
            st, prog, _, _ = req("GET", f"/api/identifications/{rid}", token=VIEW)
            check(st == 200 and prog.get("status") == "aborted",
                  f"[identifying] its progress reads aborted after the restart ({st} {prog and prog.get('status')})")

    # the recovery is the restart: a lift-up works at once, and lands with a completed run
    run = rig.lift()
    if run:
        req("POST", "/api/rig/land", {})
        done = sp.wait_run(run)
        check(done["status"] == "completed", f"after the kills a lift-up run completes ({done['status']})")
    check(server.stop() == 0, "SIGTERM: clean exit")


def main():
    return sp.run_server_test(sp.parse_server_args(), "bc-sigkill-", checks)


if __name__ == "__main__":
    sys.exit(main())
