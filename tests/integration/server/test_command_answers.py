#!/usr/bin/env python3
"""Rig commands get the loop's real answer, and a refused lift-up changes nothing (the real
bc-server on the twin, virtual rig clock).

1. A lift-up refused by the loop (after a trip, and racing a trip from another client) stores no
   run, switches no gain set (neither the stored active flag nor the loop's) and logs no command.
2. With the loop thread frozen (a cgroup-v1 freezer holding that one thread), a land is answered 504
   naming the rig state after the server's bound and is never applied, not even when the loop runs
   again; a trip says it is not confirmed, and applies once the loop runs. With the loop thread
   throttled to 1 ms of CPU per second (cgroup-v1 cpu quota), a land is taken late and answered with
   the loop's real verdict.
Python standard library only."""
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


state = sp.rig_state
wait_state = sp.wait_state


def design(m_n):
    st, gs, _, _ = req("POST", "/api/designs", {"method": "lqr", "m_n": m_n, "u_max_a": 2.0,
                                                "integral_weight": 1e6, "observer_factor": 4})
    check(st == 201 and gs["stable"], f"LQR m_n={m_n} designed")
    return gs["id"]


def snapshot():
    """What a refused lift-up must not change."""
    runs = req("GET", "/api/runs?page_size=1000", token=VIEW)[1]["runs"]
    gainsets = req("GET", "/api/gainsets?page_size=1000", token=VIEW)[1]["gainsets"]
    lift_events = [e for e in req("GET", "/api/events?kind=command&page_size=1000", token=VIEW)[1]["events"]
                   if e["details"].get("command") in ("lift", "load_gains")]
    switches = req("GET", "/api/events?kind=gain_set&page_size=1000", token=VIEW)[1]["events"]
    return {"liftup_runs": sorted(r["id"] for r in runs if r["kind"] == "liftup"),
            "gain_set_events": len(switches),
            "active": [g["id"] for g in gainsets if g["active"]],
            "loop_gain_set": state()["active_gainset_id"],
            "lift_events": len(lift_events)}


def refused_lift_changes_nothing(g1, g2):
    req("POST", f"/api/gainsets/{g1}/activate", {})
    # Sequential: tripped rig, lift-up with another gain set → refused by the loop.
    req("POST", "/api/rig/trip", {"reason": "test"})
    before = snapshot()
    st, p, _, _ = req("POST", "/api/rig/liftup", {"gainset_id": g2})
    check(st == 409, f"lift-up on a tripped rig refused ({st} {(p or {}).get('detail')})")
    time.sleep(0.3)
    after = snapshot()
    check(after == before, f"the refused lift-up changed nothing ({before} → {after})")
    req("POST", "/api/rig/reset", {})
    wait_state({"landed"})

    # Racing: a trip from a second thread at the same moment as each lift-up.
    refused = {"loop": 0, "precheck": 0}
    accepted = 0
    violations = []
    for i in range(40):
        s = state()
        if s["state"] == "tripped":
            req("POST", "/api/rig/reset", {})
        wait_state({"landed"})
        time.sleep(0.05)  # the pump has handled the landing (the previous run is closed)
        before = snapshot()
        target = g2 if before["loop_gain_set"] == g1 else g1
        out = {}

        def lift():
            out["lift"] = req("POST", "/api/rig/liftup", {"gainset_id": target})

        def trip():
            time.sleep(0.0005 * (i % 8))  # spread the trip over the lift-up's handling
            out["trip"] = req("POST", "/api/rig/trip", {"reason": "race"})

        a, b = threading.Thread(target=lift), threading.Thread(target=trip)
        a.start(), b.start()
        a.join(), b.join()
        st, p = out["lift"][0], out["lift"][1]
        if st == 202:
            accepted += 1
            continue
        detail = (p or {}).get("detail", "")
        refused["loop" if "refused" in detail else "precheck"] += 1
        time.sleep(0.3)  # events the loop emitted reach the store through the telemetry pump
        after = snapshot()
        if st != 409 or after != before:
            violations.append(f"#{i} {st} '{detail}': {before} → {after}")
    print(f"     race: {accepted} lift-ups accepted, refused {refused['loop']} by the loop, "
          f"{refused['precheck']} by the server's checks")
    check(not violations, f"every refused lift-up changed nothing ({len(violations)} did: {violations[:3]})")
    if state()["state"] == "tripped":
        req("POST", "/api/rig/reset", {})
    wait_state({"landed"})


def loop_thread_id(pid):
    """The loop's thread: on the virtual clock it is the one that runs all the time."""
    def cpu():
        out = {}
        for tid in os.listdir(f"/proc/{pid}/task"):
            try:
                fields = open(f"/proc/{pid}/task/{tid}/stat").read().rsplit(")", 1)[1].split()
                out[int(tid)] = int(fields[11]) + int(fields[12])
            except OSError:
                pass
        return out
    a = cpu()
    time.sleep(1.0)
    b = cpu()
    return max(b, key=lambda t: b[t] - a.get(t, 0))


class ThreadCgroup:
    """A cgroup-v1 group (freezer or cpu) holding one thread of the server: the loop thread can be
    frozen or throttled while every other thread of the process runs on."""

    def __init__(self, controller, tid):
        self.path = f"/sys/fs/cgroup/{controller}/bc-test-{os.getpid()}-{controller}"
        self.parent = f"/sys/fs/cgroup/{controller}"
        os.mkdir(self.path)
        self.tid = tid
        self.write("tasks", str(tid))

    def write(self, name, value):
        with open(os.path.join(self.path, name), "w") as f:
            f.write(value)

    def read(self, name):
        with open(os.path.join(self.path, name)) as f:
            return f.read().strip()

    def close(self):
        try:
            with open(os.path.join(self.parent, "tasks"), "w") as f:
                f.write(str(self.tid))
        except OSError:
            pass
        deadline = time.time() + 5
        while time.time() < deadline:
            try:
                os.rmdir(self.path)
                return
            except OSError:
                time.sleep(0.05)


def land_events():
    events = req("GET", "/api/events?kind=command&page_size=50", token=VIEW)[1]["events"]
    return [e for e in events if e["details"].get("command") == "land"]


def loop_that_does_not_run(server, g1):
    """Commands while the loop thread is frozen (not taken: 504, never applied) and while it runs
    1 ms per second (taken late: the loop's real answer)."""
    if not (os.path.isdir("/sys/fs/cgroup/freezer") and os.path.isdir("/sys/fs/cgroup/cpu")):
        # Part of this test cannot run here: a skip, or a failure where every test must run.
        check(os.environ.get("BC_REQUIRE_ALL_TESTS") != "1",
              "no cgroup-v1 freezer/cpu controllers to stop one thread here (BC_REQUIRE_ALL_TESTS=1)")
        print("skipped: no cgroup-v1 freezer/cpu controllers to stop one thread here")
        return
    st, lift, _, _ = req("POST", "/api/rig/liftup", {"gainset_id": g1})
    check(st == 202, f"lift-up ({st})")
    s = wait_state({"levitating", "tripped"})
    check(s["state"] == "levitating", f"levitating ({s['state']})")
    tid = loop_thread_id(server.proc.pid)
    lands_before = len(land_events())
    events_before = max([e["id"] for e in req("GET", "/api/events?page_size=1", token=VIEW)[1]["events"]] or [0])

    frozen = ThreadCgroup("freezer", tid)
    try:
        frozen.write("freezer.state", "FROZEN")
        deadline = time.time() + 5
        while frozen.read("freezer.state") != "FROZEN" and time.time() < deadline:
            time.sleep(0.01)
        t0 = time.time()
        st, p, _, _ = req("POST", "/api/rig/land", {})
        took = time.time() - t0
        print(f"     land with the loop thread frozen: {st} after {took:.2f} s: {(p or {}).get('detail')}")
        check(st == 504 and (p or {}).get("state") == "levitating" and "not applied" in (p or {}).get("detail", ""),
              f"a command the loop does not take is 504 with the rig state, never 409 ({st} {p})")
        trip_t0 = time.time()
        st, p, _, _ = req("POST", "/api/rig/trip", {"reason": "frozen loop"})
        check(st in (503, 504) and time.time() - trip_t0 < 10, f"a trip the loop cannot confirm says so ({st} {(p or {}).get('detail')})")
    finally:
        frozen.write("freezer.state", "THAWED")
        frozen.close()
    s = wait_state({"tripped"}, 10)
    check(s["state"] == "tripped", f"the requested trip applies when the loop runs again ({s['state']})")
    time.sleep(0.5)
    landing = [e for e in req("GET", "/api/events?kind=state_change&page_size=20", token=VIEW)[1]["events"]
               if e["details"].get("state") == "landing" and e["id"] > events_before]
    check(len(land_events()) == lands_before and not landing,
          f"the withdrawn land was never applied nor logged ({len(land_events()) - lands_before} events, {len(landing)} landings)")
    req("POST", "/api/rig/reset", {})
    wait_state({"landed"})

    st, lift, _, _ = req("POST", "/api/rig/liftup", {"gainset_id": g1})
    s = wait_state({"levitating", "tripped"})
    check(s["state"] == "levitating", f"levitating again ({s['state']})")
    throttled = ThreadCgroup("cpu", tid)
    answers = []
    try:
        throttled.write("cpu.cfs_period_us", "1000000")
        throttled.write("cpu.cfs_quota_us", "1000")  # 1 ms of CPU per second: ~100 cycles, then ~1 s of nothing
        time.sleep(1.2)
        for body, path in (({}, "/api/rig/land"), ({"speed_rpm": 0}, "/api/rig/rotate"),
                           ({"speed_rpm": 0}, "/api/rig/rotate"), ({"speed_rpm": 0}, "/api/rig/rotate")):
            t0 = time.time()
            st, p, _, _ = req("POST", path, body)
            answers.append((path.rsplit("/", 1)[1], st, round(time.time() - t0, 2), (p or {}).get("detail")))
    finally:
        throttled.write("cpu.cfs_quota_us", "-1")
        throttled.close()
    print(f"     commands with the loop thread at 1 ms of CPU per second: {answers}")
    check(answers[0][1] == 202, f"a land taken late gets the loop's real answer ({answers[0]})")
    # Each refusal is the loop's own reason, or, where the throttled thread did not take it within
    # the server's 5 s (one in three on the loaded CI machine), a 504 that says so and names the
    # state: never a 409 that reads as a wrong state without the loop having said it.
    own = [a for a in answers[1:] if a[1] == 409 and "no reply" not in (a[3] or "") and "rotat" in (a[3] or "")]
    timed_out = [a for a in answers[1:] if a[1] == 504 and "did not take the command" in (a[3] or "")
                 and "(rig " in (a[3] or "")]
    check(own and len(own) + len(timed_out) == len(answers) - 1,
          f"refusals taken late are the loop's own reasons, or a 504 naming the timeout ({answers[1:]})")
    s = wait_state({"landed"})
    check(s["state"] == "landed", f"and it was applied ({s['state']})")
    check(len(land_events()) == lands_before + 1, "one land command event")


def checks(server, tmp):
    server.start()
    req("POST", "/api/control/take", {})
    g1, g2 = design(25e-6), design(30e-6)
    refused_lift_changes_nothing(g1, g2)
    loop_that_does_not_run(server, g1)
    check(server.stop() == 0, "SIGTERM: clean exit")


def main():
    return sp.run_server_test(sp.parse_server_args(), "bc-command-answers-", checks)


if __name__ == "__main__":
    sys.exit(main())
