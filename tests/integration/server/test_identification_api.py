#!/usr/bin/env python3
"""Step VI over REST against the real bc-server process on the twin (virtual rig clock):
identification (happy path with a short plan, live stream messages, progress and its time left,
bad inputs, wrong state, roles), abort (points kept, rotor stays up), FRF exports (CSV parsed,
.mat parsed with a small MAT-5 reader from the standard library), retune (stable gain set that
activates and keeps the rotor up) and a rotation run. Python standard library only.

The numbers are judged against truths the server did not start from (ident_truth.py): the twin is
config/rig-sim.json with the model's rigid-body data (the fit holds the mass); the measured G
against the twin's linearisation for the configuration this test wrote (`commission --step
twin-frf`, itself checked against a closed form), the ISO 14839-3 peak and the 1x response against
the active gain set's controller closed around that truth, K and the mode against the values the
test wrote."""
import json
import math
import os
import shutil
import signal
import socket
import struct
import sys
import tempfile
import time
import zlib

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import test_process as sp  # noqa: E402  (Server, request, ws_* helpers)
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "support"))
import ident_truth as truth  # noqa: E402  (independent truths: tests/support/ident_truth.py)

OP, VIEW = sp.OP, sp.VIEW
check = sp.check


def req(method, path, body=None, token=OP, **kw):
    return sp.request(method, path, body, token=token, **kw)


def wait_state(want, timeout_s=20.0):
    deadline = time.time() + timeout_s
    state = None
    while time.time() < deadline:
        state = req("GET", "/api/rig/state", token=VIEW)[1]
        if state["state"] in want:
            return state
        time.sleep(0.05)
    return state


def wait_identification(run_id, timeout_s=60.0, on_progress=None):
    deadline = time.time() + timeout_s
    p = None
    while time.time() < deadline:
        st, p, _, _ = req("GET", f"/api/identifications/{run_id}", token=VIEW)
        if on_progress:
            on_progress(p)
        if st == 200 and p["status"] != "running":
            return p
        time.sleep(0.1)
    return p


def levitate_twin():
    """Designs the default rigid LQR (Kalman observer), activates it and lifts (control held), as a
    user must before anything is identified; returns the lift-up answer, or None if the rotor did
    not levitate."""
    st, gs, _, _ = req("POST", "/api/designs", {"method": "lqr"})
    check(st == 201 and gs["stable"], "LQR designed")
    req("POST", f"/api/gainsets/{gs['id']}/activate", {})
    st, lift, _, _ = req("POST", "/api/rig/liftup", {"gainset_id": gs["id"], "profile": "ramp", "ramp_s": 0.2})
    check(st == 202, "lift-up accepted")
    state = wait_state({"levitating", "tripped"})
    check(state["state"] == "levitating", f"levitating ({state['state']})")
    return lift if state["state"] == "levitating" else None


def check_held(rt):
    """The retune answer names the rigid-body data the fit held: the model's (machine.json) mass."""
    held = rt["fit"].get("held") or {}
    prov = held.get("mass_provenance") or {}
    check(held.get("mass_kg") == TWIN["machine"]["mass_kg"] and prov.get("source") and held.get("from_model", {}).get("id"),
          f"retune answer names the mass it held and where it came from ({held.get('mass_kg')} kg, {prov.get('source')}, "
          f"model {held.get('from_model')})")


def multisine_checks():
    """The default method: a short multisine (the same band as the stepped sine's short plan), its FRF
    against the twin's plant, its distortion report, and a retune from it."""
    body = {"f_min_hz": 10, "f_max_hz": 700, "points": 16, "extra_frequencies_hz": [560, 580, 600, 620, 640]}
    st, started, _, _ = req("POST", "/api/identifications", body)
    check(st == 202 and started.get("method") == "multisine" and started["records_planned"] % 4 == 0,
          f"multisine identification started (default method, {started.get('records_planned')} records planned)")
    if st != 202:
        return
    rid = started["run_id"]
    blocks_seen = set()

    def note(p):
        if p and p.get("current") and "block" in p["current"]:
            blocks_seen.add(p["current"]["block"])
    t = time.time()
    final = wait_identification(rid, 120, note)
    check(final["status"] == "completed" and final["records_published"] == started["records_planned"],
          f"multisine completed, every record ({final['status']}, {final['records_published']} of "
          f"{started['records_planned']}, {time.time() - t:.1f} s wall, rig {final['rig_elapsed_s']:.1f} s)")
    check(len(blocks_seen) >= 2, f"progress names the block being measured ({sorted(blocks_seen)})")
    st, frf, _, _ = req("GET", f"/api/runs/{rid}/frf", token=VIEW)
    check(st == 200 and frf.get("method") == "multisine" and frf["frf"] is not None, "multisine FRF stored")
    if st != 200 or frf["frf"] is None:
        return
    worst_db, worst_deg, outliers, points, where = frf_vs_truth(frf["frf"])
    check(worst_db < 1.0 and worst_deg < 5.0 and outliers == 0 and points >= 40,
          f"multisine G within 1 dB / 5 deg of the twin's plant ({points} element-points, worst {worst_db:.2f} dB, "
          f"{worst_deg:.2f} deg, {outliers} outside {OUTLIER_SIGMAS:g} sigma; {where})")
    nl = frf.get("nonlinear_distortion")
    check(nl is not None and not nl["odd_shows"] and not nl["even_shows"] and len(nl["channels"]) == 4,
          f"no nonlinear distortion above the noise ({nl and nl['summary']})")
    check(frf.get("peak_current_a") is not None and frf["peak_current_a"] <= 8.0,
          f"every excited cycle inside the 8 A envelope ({frf.get('peak_current_a')})")
    st, rt, _, _ = req("POST", "/api/retune", {"identification_run_id": rid})
    check(st == 201, f"retune from the multisine: 201 ({st})")
    if st == 201:
        fit, rig = rt["fit"]["parameters"], TWIN["rig"]
        errors = [fit["position_stiffness_n_per_m"][0] / rig["bearing_d"]["position_stiffness_n_per_m"] - 1,
                  fit["position_stiffness_n_per_m"][1] / rig["bearing_nd"]["position_stiffness_n_per_m"] - 1,
                  fit["current_stiffness_n_per_a"][0] / rig["bearing_d"]["current_stiffness_n_per_a"] - 1,
                  fit["current_stiffness_n_per_a"][1] / rig["bearing_nd"]["current_stiffness_n_per_a"] - 1]
        f_err = fit["bending_frequency_hz"] / rig["bending"]["frequency_hz"] - 1
        check(all(abs(x) < 0.01 for x in errors) and abs(f_err) < 0.005,
              f"multisine retune: K_x, K_i within 1 %, mode within 0.5 % ({', '.join(f'{100 * x:+.2f} %' for x in errors)}; "
              f"mode {100 * f_err:+.3f} %)")
        check_held(rt)


def state_gainset():
    return req("GET", "/api/rig/state", token=VIEW)[1]["active_gainset_id"]


def problem(st, p, status, field):
    return st == status and isinstance(p, dict) and (field is None or p.get("field") == field)


# --- minimal MATLAB level-5 reader (enough for libmatio's output: compressed or plain numeric arrays) ---
def mat5_variables(data):
    check(data[:10] == b"MATLAB 5.0", ".mat file has the MATLAB 5.0 header")
    out, pos = {}, 128
    while pos + 8 <= len(data):
        dtype, nbytes = struct.unpack_from("<II", data, pos)
        body = data[pos + 8: pos + 8 + nbytes]
        pos += 8 + nbytes + ((8 - nbytes % 8) % 8 if dtype != 15 else 0)
        if dtype == 15:  # miCOMPRESSED
            inner = zlib.decompress(body)
            dtype, nbytes = struct.unpack_from("<II", inner, 0)
            body = inner[8: 8 + nbytes]
        if dtype == 14:  # miMATRIX
            name, value = mat5_matrix(body)
            out[name] = value
    return out


def mat5_elements(body):
    pos = 0
    while pos + 8 <= len(body):
        dtype, nbytes = struct.unpack_from("<II", body, pos)
        if dtype >> 16:  # small element: 4 bytes of data in the tag
            yield dtype & 0xFFFF, body[pos + 4: pos + 4 + (dtype >> 16)]
            pos += 8
        else:
            yield dtype, body[pos + 8: pos + 8 + nbytes]
            pos += 8 + nbytes + (8 - nbytes % 8) % 8


def mat5_matrix(body):
    elems = list(mat5_elements(body))
    flags = struct.unpack_from("<I", elems[0][1], 0)[0]
    complex_ = bool(flags & 0x800)
    dims = struct.unpack("<%di" % (len(elems[1][1]) // 4), elems[1][1])
    name = elems[2][1].decode()
    fmt = {9: "d", 7: "f", 5: "i", 6: "I"}

    def numbers(e):
        t, raw = e
        return struct.unpack("<%d%s" % (len(raw) // struct.calcsize(fmt[t]), fmt[t]), raw)
    re = numbers(elems[3])
    values = [complex(a, b) for a, b in zip(re, numbers(elems[4]))] if complex_ else list(re)
    return name, {"dims": dims, "values": values}  # column-major


TWIN = {}   # rig_sim_file, rig (values), machine (values), commission
LIFT = {}   # gainset_id: the gain set the rotor was lifted with


def check_twin_truth():
    """The CLI's twin plant against the closed form of the twin's parameters (rigid rotor + mode by
    modal superposition, first-order current loop) where the current loop's lag is small: below 80 Hz
    the twin's PI loop with its sampling delay and the first-order form differ by < 0.3 % and 0.3 deg."""
    f = [20.0, 40.0, 80.0]
    cli = truth.twin_plant(TWIN["commission"], TWIN["rig_sim_file"], f)
    worst_mag, worst_deg = 0.0, 0.0
    for k, fk in enumerate(f):
        cf = truth.closed_form_plant(TWIN["rig"], fk)
        for i, j in ((0, 0), (1, 1), (2, 2), (3, 3), (0, 2), (2, 0), (1, 3), (3, 1)):
            r = cli[k][i][j] / cf[i][j]
            worst_mag = max(worst_mag, abs(abs(r) - 1.0))
            worst_deg = max(worst_deg, abs(math.degrees(math.atan2(r.imag, r.real))))
    check(worst_mag < 0.01 and worst_deg < 1.0,
          f"twin-frf equals the closed form at 20-80 Hz (worst {100 * worst_mag:.3f} %, {worst_deg:.3f} deg)")


CONFIDENT_SIGMA = 0.025   # an element-point whose own sigma is at most 2.5 % claims better than 1 dB / 5 deg at 3 sigma
# An element-point off by more than 1 dB / 5 deg must be within this many of its own sigma. Each run
# has its own noise realisation (its start against the twin's noise differs): with 3 sigma, about
# 0.3 % of ~200 element-points per plan exceed it by chance, and one did in one run of eight; at 4
# sigma the chance is 6e-5 per point.
OUTLIER_SIGMAS = 4.0


def frf_vs_truth(frf):
    """(worst dB, worst deg over the confident element-points, points outside 1 dB / 5 deg and OUTLIER_SIGMAS,
    element-points, where the worst is) of the stored G against the twin's plant: every element at
    least 0.1 x its row's largest (a diagonal notch between the rigid body and the mode is 1/20 of
    its row). Confident: the estimate's own relative_std at most CONFIDENT_SIGMA; a cross term near a
    tenth of its row has sigma ~10 % on this short plan even at coherence 0.99 (MIMO amplification)."""
    f = frf["frequency_hz"]
    t = truth.twin_plant(TWIN["commission"], TWIN["rig_sim_file"], f)
    worst_db = worst_deg = 0.0
    outliers = points = 0
    where, outlier_at = "", []
    for k in range(len(f)):
        for i in range(4):
            row = max(abs(v) for v in t[k][i])
            for j in range(4):
                if abs(t[k][i][j]) < 0.1 * row:
                    continue
                points += 1
                g = complex(*frf["G"][k][i][j])
                r = g / t[k][i][j]
                d_db = abs(20 * math.log10(abs(r)))
                d_deg = abs(math.degrees(math.atan2(r.imag, r.real)))
                sigma = frf["relative_std"][k][i][j]
                if sigma <= CONFIDENT_SIGMA:
                    if d_db > worst_db or d_deg > worst_deg:
                        where = (f"{f[k]:.1f} Hz G{i}{j} {d_db:.2f} dB {d_deg:.2f} deg, coherence "
                                 f"{frf['coherence'][k][i][j]:.4f}, sigma {100 * sigma:.2f} %, {abs(t[k][i][j]) / row:.2f} of its row")
                    worst_db, worst_deg = max(worst_db, d_db), max(worst_deg, d_deg)
                n = OUTLIER_SIGMAS
                if (d_db > 1.0 and d_db > 20 * math.log10(1 + n * sigma)) or (d_deg > 5.0 and d_deg > math.degrees(n * sigma)):
                    outliers += 1
                    outlier_at.append(f"{f[k]:.1f} Hz G{i}{j} {d_db:.2f} dB {d_deg:.2f} deg sigma {100 * sigma:.1f} %")
    if outlier_at:
        where += "; outside: " + ", ".join(outlier_at)
    return worst_db, worst_deg, outliers, points, where


def expected_sensitivity_peak(gainset, frequencies_hz):
    """max over axes and frequencies of |S_i,jj| of the gain set's controller closed around the twin."""
    plants = truth.twin_plant(TWIN["commission"], TWIN["rig_sim_file"], frequencies_hz)
    ts = TWIN["machine"]["sample_time_s"]
    peak = 0.0
    for f, p in zip(frequencies_hz, plants):
        s_i = truth.input_sensitivity(truth.controller_frf(gainset, f, ts), p)
        peak = max(peak, max(abs(s_i[j][j]) for j in range(4)))
    return peak


def zone_of(peak):
    return "A" if peak <= 3.0 else "B" if peak <= 4.0 else "C" if peak <= 5.0 else "D"


def main():
    args = sp.parse_server_args()
    tmp = tempfile.mkdtemp(prefix="bc-ident-test-")
    config_dir, rig, machine = truth.write_twin_config(args.repo, tmp)
    TWIN.update(rig_sim_file=os.path.join(config_dir, "rig-sim.json"), rig=rig, machine=machine,
                commission=os.environ.get("BC_COMMISSION", ""))
    check(os.access(TWIN["commission"], os.X_OK), f"BC_COMMISSION names the commission tool ({TWIN['commission']!r})")
    server = sp.configured_server(args, tmp, config_dir=config_dir)
    t0 = time.time()
    server.start()
    try:
        check_twin_truth()
        running_id = run_checks()
        check(server.stop() == 0, "SIGTERM during an identification: clean exit")
        if running_id:
            server.start()
            st, run, _, _ = req("GET", f"/api/runs/{running_id}", token=VIEW)
            check(st == 200 and run["status"] == "aborted", f"identification ended by the shutdown is aborted ({run.get('status')}, {run.get('status_detail')})")
            st, frf, _, _ = req("GET", f"/api/runs/{running_id}/frf", token=VIEW)
            check(st == 200 and len(frf["points"]) >= 2, f"its finished points were stored ({len(frf['points'])})")
            check(server.stop() == 0, "SIGTERM: clean exit")
    finally:
        if server.proc.poll() is None:
            server.proc.kill()
    print(f"identification API test: {time.time() - t0:.1f} s")
    if sp.failures:
        print(f"{len(sp.failures)} failures; server log in {tmp}")
        return 1
    shutil.rmtree(tmp, ignore_errors=True)
    return 0


def run_checks():
    short = {"method": "stepped_sine", "inputs": ["x_D", "y_D", "x_ND", "y_ND"], "f_min_hz": 10, "f_max_hz": 700, "points": 16,
             # the default abort envelope (8 A): near the 600 Hz bending mode the rigid LQR's current demand
             # rings past what the previous point predicts; the envelope guard backs off instead of aborting
             "extra_frequencies_hz": [560, 580, 600, 620, 640]}
    # 16 log points: with fewer below 100 Hz the fitted K_x, K_i spread by about 1 % from run to run
    n_f = 16 + 5
    spec = req("GET", "/api/openapi.json", token=None)[1]
    for path in ("/api/identifications", "/api/identifications/{run_id}", "/api/identifications/{run_id}/abort",
                 "/api/runs/{id}/frf", "/api/retune"):
        check(path in spec.get("paths", {}), f"OpenAPI lists {path}")
    # auth and roles
    st, p, _, _ = req("POST", "/api/identifications", short, token=None)
    check(st == 401, "identification without token: 401")
    st, p, _, _ = req("POST", "/api/identifications", short, token=VIEW)
    check(st == 403, "identification as viewer: 403")
    st, _, _, _ = req("POST", "/api/control/take", {})
    check(st == 200, "control taken")
    # bad inputs (checked before the rig state, nothing changes)
    bad = [({"inputs": "x_D"}, 400, "inputs"), ({"inputs": ["q"]}, 422, "inputs"), ({"inputs": []}, 422, "inputs"),
           ({"inputs": ["x_D", "x_D"]}, 422, "inputs"), ({"inputs": [3]}, 400, "inputs"),
           ({"f_min_hz": "low"}, 400, "f_min_hz"), ({"f_max_hz": 1e6}, 422, "f_max_hz"),
           ({"f_min_hz": 100, "f_max_hz": 50}, 422, "f_max_hz"), ({"points": 0}, 422, "points"),
           ({"points": 2.5}, 400, "points"), ({"points": 1000}, 422, "points"),
           ({"target_displacement_m": -1}, 422, "target_displacement_m"),
           ({"displacement_limit_m": 1.0}, 422, "displacement_limit_m"),
           ({"current_limit_a": 1e3}, 422, "current_limit_a"), ({"refine_mode": "yes"}, 400, "refine_mode"),
           ({"extra_frequencies_hz": [5, "x"]}, 400, "extra_frequencies_hz"), ({"bogus": 1}, 400, "bogus"),
           # the method and the fields of the other method; the multisine excites the four radial inputs together
           ({"method": "chirp"}, 422, "method"), ({"method": 3}, 400, "method"),
           ({"blocks": 3}, 422, "blocks"), ({"method": "stepped_sine", "periods": 4}, 422, "periods"),
           ({"inputs": ["x_D"]}, 422, "inputs"), ({"orthogonal_blocks": 5}, 422, "orthogonal_blocks")]
    for body, status, field in bad:
        st, p, _, _ = req("POST", "/api/identifications", body)
        check(problem(st, p, status, field), f"identification {json.dumps(body)} -> {status} naming {field} (got {st} {p and p.get('field')})")
    st, p, _, _ = req("POST", "/api/identifications", short)
    check(st == 409 and "landed" in p.get("detail", ""), f"identification while landed: 409 naming the state ({st} {p and p.get('detail')})")
    runs = req("GET", "/api/runs?kind=identification", token=VIEW)[1]
    check(runs["runs"] == [], "refused requests created no run")

    lift = levitate_twin()
    if lift is None:
        return
    LIFT["gainset_id"] = state_gainset()

    # WebSocket: collect ident_* messages
    ws, status, _ = sp.ws_connect("/api/stream?token=" + VIEW)
    check(status == 101, "stream connected")
    ws.settimeout(0.2)

    # happy path
    t_start = time.time()
    st, started, _, _ = req("POST", "/api/identifications", short)
    check(st == 202 and started["run_id"] > 0 and started["records_planned"] == n_f * 4,
          f"identification started: 202 with run_id, records_planned ({st} {started})")
    if st != 202:
        return
    run_id = started["run_id"]
    check(started["parent_run_id"] == lift["run_id"], "identification run's parent is the recording lift-up run")
    st, p, _, _ = req("POST", "/api/identifications", short)
    check(st == 409 and str(run_id) in p["detail"], "second identification while one runs: 409")
    st, run, _, _ = req("GET", f"/api/runs/{run_id}", token=VIEW)
    check(st == 200 and run["kind"] == "identification" and run["status"] == "running", "run of kind identification exists at once")
    estimates, late_estimates = [], []

    def note(p):
        # the estimate once the first input is done (its points teach the estimator the real durations),
        # and once three of the four are
        if p and p["status"] == "running" and p["records_published"] >= n_f and not estimates:
            estimates.append((time.time() - t_start, p["planned_s"], p["elapsed_s"], p["time_left_s"], p["planned_rig_s"]))
        if p and p["status"] == "running" and p["records_published"] >= 3 * n_f and not late_estimates:
            late_estimates.append(p["planned_rig_s"])
    messages = {"ident_point": [], "ident_progress": [], "ident_done": []}
    final = None
    deadline = time.time() + 90
    while time.time() < deadline:
        try:
            drain_until = time.time() + 0.03
            while time.time() < drain_until:
                op, payload = sp.ws_recv(ws)
                if op == 1:
                    m = json.loads(payload)
                    if m.get("op") in messages and m.get("run_id") == run_id:
                        messages[m["op"]].append(m)
        except (socket.timeout, TimeoutError):
            pass
        ws.settimeout(0.02)
        st, prog, _, _ = req("GET", f"/api/identifications/{run_id}", token=VIEW)
        note(prog)
        if os.environ.get("BC_IDENT_TRACE"):
            print("   trace", prog["records_published"], round(prog["rig_elapsed_s"], 2), round(prog["planned_rig_s"], 2))
        if prog["status"] != "running" and messages["ident_done"]:
            final = prog
            break
    wall = time.time() - t_start
    ws.close()
    check(final is not None and final["status"] == "completed", f"identification completed ({final and final['status']}, {final and final['detail']})")
    if final is None:
        return
    check(final["records_published"] == final["records_planned"] == 4 * n_f, "every point published")
    print(f"  identification: {wall:.1f} s wall, rig {final['rig_elapsed_s']:.2f} s; nominal {started['nominal_s']:.2f} s rig, "
          f"first estimate {started['planned_rig_s']:.2f} s rig; after one input (t, planned, elapsed, left): {estimates}")
    check(bool(estimates), "progress sampled after the first input")
    if estimates:
        at, planned, _, _, planned_rig = estimates[0]
        real_rig = final["rig_elapsed_s"]
        # rig time does not depend on how fast the twin runs on this machine. After the first of four
        # inputs every later point is predicted from its twin on that input, so the estimate is as good
        # as the inputs are alike: x_D, measured first, took 9-25 % longer than the mean in 19 runs
        # here (it adapts and backs off more near the mode), so within 35 %; after three inputs,
        # within 10 % (measured 4-8 %). The nominal plan is ~70 % short.
        check(abs(planned_rig - real_rig) < 0.35 * real_rig,
              f"time left honest: {planned_rig:.2f} s rig predicted after one input vs {real_rig:.2f} s real "
              f"(the schedule's nominal {started['nominal_s']:.2f} s)")
        if late_estimates:
            check(abs(late_estimates[0] - real_rig) < 0.10 * real_rig,
                  f"time left honest after three inputs: {late_estimates[0]:.2f} s rig predicted vs {real_rig:.2f} s real")
    pts = messages["ident_point"]
    check(len(pts) == 4 * n_f and [m["index"] for m in pts] == list(range(4 * n_f)), f"{4 * n_f} ident_point messages in order ({len(pts)})")
    check(all(len(m["responses"]) == 4 and all(0 <= r["coherence"] <= 1 for r in m["responses"]) for m in pts),
          "ident_point carries 4 outputs with coherence")
    # (the guard rests only at the minimum amplitude or after its 6 back-offs of one point)
    check(all(m["peak_current_a"] <= 0.8 * 8.0 + 1e-9 or m["backoffs"] == 6 or m["amplitude_a"] <= 0.005 for m in pts),
          f"every measurement inside the guard band 0.8 x 8 A (max {max(m['peak_current_a'] for m in pts):.2f} A, "
          f"{sum(m['backoffs'] for m in pts)} back-offs)")
    check(len(messages["ident_progress"]) >= 2, f"ident_progress messages ({len(messages['ident_progress'])})")
    st, state = 0, req("GET", "/api/rig/state", token=VIEW)[1]
    check(state["state"] == "levitating", "rotor levitating after the identification")

    st, frf, _, _ = req("GET", f"/api/runs/{run_id}/frf", token=VIEW)
    check(st == 200 and frf["status"] == "completed" and frf["frf"] is not None, "frf stored")
    f = frf["frf"]["frequency_hz"]
    check(len(f) == n_f and len(frf["points"]) == 4 * n_f, f"{n_f} radial frequencies, {4 * n_f} points ({len(f)})")
    # against the twin's linearisation for the configuration this test wrote (ident_truth.py)
    worst_db, worst_deg, outliers, points, where = frf_vs_truth(frf["frf"])
    check(worst_db < 1.0 and worst_deg < 5.0 and points >= 40,
          f"G within 1 dB / 5 deg of the twin's linearised plant where its sigma <= 2.5 % ({points} element-points, worst "
          f"{worst_db:.2f} dB, {worst_deg:.2f} deg; last worst: {where})")
    check(outliers == 0, f"nowhere off by more than 1 dB / 5 deg and {OUTLIER_SIGMAS:g} of its own relative_std ({outliers} points"
          f"{'; ' + where if outliers else ''})")
    iso3, iso2 = frf["iso14839_3"], frf["iso14839_2"]
    active = req("GET", f"/api/gainsets/{LIFT['gainset_id']}", token=VIEW)[1]
    expected = expected_sensitivity_peak(active, frf["frf"]["frequency_hz"])
    check(iso3 is not None and len(iso3["axes"]) == 4 and iso3["limits"]["ab"] == 3.0 and iso3["source"]
          and abs(iso3["worst_peak"] - expected) < 0.05 * expected and iso3["zone"] == zone_of(expected),
          f"ISO 14839-3 of the lift-up gain set: {iso3 and iso3['worst_peak']:.3f} zone {iso3 and iso3['zone']}, "
          f"expected {expected:.3f} zone {zone_of(expected)} (its controller closed around the twin)")
    check(iso2 is not None and iso2["zone"] == "A", f"ISO 14839-2 orbit zone A ({iso2 and iso2['ends']})")
    mode = frf["mode"]
    f_mode = TWIN["rig"]["bending"]["frequency_hz"]
    check(mode is not None and mode["found"] and abs(mode["frequency_hz"] - f_mode) < 0.01 * f_mode,
          f"first flexible mode within 1 % of the twin's {f_mode} Hz ({mode and mode['frequency_hz']:.1f} Hz)")

    # exports
    st, _, ctype, text = req("GET", f"/api/runs/{run_id}/frf?format=csv", token=VIEW)
    rows = text.decode().strip().split("\n")
    check(st == 200 and ctype.startswith("text/csv") and rows[0].startswith("frequency_hz,output,input,G_re")
          and len(rows) == 1 + n_f * 16, f"CSV export: header + {n_f}x16 rows ({len(rows)})")
    g00 = [complex(float(r.split(",")[3]), float(r.split(",")[4])) for r in rows[1:] if r.split(",")[1:3] == ["x_D", "x_D"]]
    check(all(abs(a - complex(*frf["frf"]["G"][k][0][0])) <= 1e-9 * abs(a) for k, a in enumerate(g00)), "CSV G equals the JSON G")
    st, _, ctype, data = req("GET", f"/api/runs/{run_id}/frf?format=mat", token=VIEW)
    check(st == 200 and ctype == "application/x-matlab-data", f".mat export ({st} {ctype})")
    if st == 200:
        mat = mat5_variables(data)
        check(set(mat) >= {"frequency_hz", "G", "S_i", "coherence", "G_model"}, f".mat variables {sorted(mat)}")
        if "G" in mat:
            check(list(mat["G"]["dims"]) == [4, 4, n_f], f".mat G is 4x4x{n_f} ({mat['G']['dims']})")
            # column-major: G(i, j, k) at i + 4j + 16k
            ok = all(abs(mat["G"]["values"][i + 4 * j + 16 * k] - complex(*frf["frf"]["G"][k][i][j])) <= 1e-9 * abs(mat["G"]["values"][i + 4 * j + 16 * k])
                     for k in range(n_f) for i in range(4) for j in range(4))
            check(ok and all(abs(a - b) < 1e-9 for a, b in zip(mat["frequency_hz"]["values"], f)), ".mat G and frequencies equal the JSON")
    st, p, _, _ = req("GET", f"/api/runs/{run_id}/frf?format=xls", token=VIEW)
    check(problem(st, p, 422, "format"), "frf format=xls: 422")
    st, p, _, _ = req("GET", f"/api/runs/{lift['run_id']}/frf", token=VIEW)
    check(st == 404, "frf of a lift-up run: 404")

    # samples of the lift-up run (it recorded the identification) as .mat: a window, read back and
    # compared bit for bit (float32) with the samples endpoint
    lift_samples = f"/api/runs/{lift['run_id']}"
    chans = "x_d_m,i_ref_q_d_a"
    st, _, ctype, data = req("GET", f"{lift_samples}/export?format=mat&channels={chans}&from=0.5&to=0.6", token=VIEW)
    check(st == 200 and ctype == "application/x-matlab-data", f"samples .mat export ({st} {ctype})")
    if st == 200:
        mat = mat5_variables(data)
        ref = req("GET", f"{lift_samples}/samples?channels={chans}&from=0.5&to=0.6&max_points=100000", token=VIEW)[1]
        check(set(mat) == {"t_s", "sample_rate_hz", "x_d_m", "i_ref_q_d_a"}, f"samples .mat variables {sorted(mat)}")
        if set(mat) >= {"t_s", "x_d_m", "i_ref_q_d_a"}:
            n = len(ref["t_s"])
            check(1999 <= n <= 2001 and list(mat["x_d_m"]["dims"]) == [n, 1] and mat["sample_rate_hz"]["values"] == [20000.0],
                  f"0.1 s at 20 kHz: {n} samples, dims {mat['x_d_m']['dims']}")
            f32 = lambda v: struct.unpack("<f", struct.pack("<f", v))[0]
            check(all(abs(a - b) < 1e-9 for a, b in zip(mat["t_s"]["values"], ref["t_s"]))
                  and [f32(v) for v in ref["values"][0]] == list(mat["x_d_m"]["values"])
                  and [f32(v) for v in ref["values"][1]] == list(mat["i_ref_q_d_a"]["values"]),
                  "samples .mat equals the samples endpoint (times, float32 values)")
    for query, status, field in [("format=mat&from=0&to=1e5", 422, "to"), ("format=mat&channels=nope", 422, "channels"),
                                 ("format=mat&from=0.6&to=0.5", 422, "to"), ("format=mat&from=x", 400, "from"),
                                 ("from=0.5", 400, "from"), ("format=xls", 422, "format")]:
        st, p, _, _ = req("GET", f"{lift_samples}/export?{query}", token=VIEW)
        check(problem(st, p, status, field), f"samples export ?{query}: {status} naming {field} (got {st} {p and p.get('field')})")

    # retune
    for body, status, field in [({}, 400, "identification_run_id"), ({"identification_run_id": "1"}, 400, "identification_run_id"),
                                ({"identification_run_id": 99999}, 404, "identification_run_id"),
                                ({"identification_run_id": lift["run_id"]}, 422, "identification_run_id"),
                                ({"identification_run_id": run_id, "max_input_a": -1}, 422, "max_input_a"),
                                ({"identification_run_id": run_id, "bogus": 1}, 400, "bogus")]:
        st, p, _, _ = req("POST", "/api/retune", body)
        check(problem(st, p, status, field), f"retune {json.dumps(body)} -> {status} ({st} {p and p.get('detail')})")
    st, rt, _, _ = req("POST", "/api/retune", {"identification_run_id": run_id}, token=VIEW)
    check(st == 403, "retune as viewer: 403")
    t = time.time()
    st, rt, _, _ = req("POST", "/api/retune", {"identification_run_id": run_id})
    check(st == 201 and rt["design"]["stable"], f"retune: 201, stable ({st} {rt if st != 201 else ''})")
    if st == 201:
        fit = rt["fit"]["parameters"]
        print(f"  retune {time.time() - t:.2f} s: K_x {fit['position_stiffness_n_per_m']}, K_i {fit['current_stiffness_n_per_a']}, "
              f"f {fit['bending_frequency_hz']:.1f} Hz; fit rms {rt['fit']['initial_rms']:.3f} -> {rt['fit']['final_rms']:.3f}; "
              f"peak {rt['design']['worst_peak']:.2f} zone {rt['design']['zone']} (on measured {rt['design']['predicted_on_measured']['worst_peak']:.2f})")
        rig = TWIN["rig"]
        true_kx = [rig["bearing_d"]["position_stiffness_n_per_m"], rig["bearing_nd"]["position_stiffness_n_per_m"]]
        true_ki = [rig["bearing_d"]["current_stiffness_n_per_a"], rig["bearing_nd"]["current_stiffness_n_per_a"]]
        errors = [fit["position_stiffness_n_per_m"][e] / true_kx[e] - 1 for e in range(2)] + \
                 [fit["current_stiffness_n_per_a"][e] / true_ki[e] - 1 for e in range(2)]
        check(all(abs(x) < 0.01 for x in errors),
              f"fitted K_x, K_i per bearing within 1 % of the twin's ({', '.join(f'{100 * x:+.2f} %' for x in errors)})")
        f_err = fit["bending_frequency_hz"] / rig["bending"]["frequency_hz"] - 1
        check(abs(f_err) < 0.005, f"fitted bending mode within 0.5 % of the twin's ({100 * f_err:+.3f} %)")
        check_held(rt)
        check(rt["design"]["zone"] in "AB", f"retuned sensitivity peak in zone A/B ({rt['design']['worst_peak']:.2f})")
        st, model, _, _ = req("GET", f"/api/models/{rt['model_id']}", token=VIEW)
        check(st == 200 and model["name"] == "rig_identified" and "flexible_model" in model["provenance"], "identified model stored")
        st, act, _, _ = req("POST", f"/api/gainsets/{rt['gainset_id']}/activate", {})
        check(st == 200, f"retuned gain set activates ({st} {act if st != 200 else ''})")
        time.sleep(1.0)
        state = req("GET", "/api/rig/state", token=VIEW)[1]
        check(state["state"] == "levitating" and state["active_gainset_id"] == rt["gainset_id"],
              f"levitating on the retuned gain set ({state['state']}, {state['active_gainset_id']})")

    multisine_checks()

    # abort keeps points and the rotor up
    st, started, _, _ = req("POST", "/api/identifications", {"method": "stepped_sine", "f_min_hz": 1, "f_max_hz": 750, "points": 40})
    check(st == 202, f"long identification started ({st} {started if st != 202 else ''})")
    if st == 202:
        rid = started["run_id"]
        deadline = time.time() + 30
        while time.time() < deadline and req("GET", f"/api/identifications/{rid}", token=VIEW)[1]["records_published"] < 3:
            time.sleep(0.05)
        st, p, _, _ = req("POST", f"/api/identifications/{rid}/abort", {}, token=VIEW)
        check(st == 403, "abort as viewer: 403")
        st, _, _, _ = req("POST", f"/api/identifications/{rid}/abort", {})
        check(st == 202, "abort accepted")
        final = wait_identification(rid, 30)
        check(final["status"] == "aborted" and final["abort_reason"] == "requested", f"run aborted ({final['status']}, {final['abort_reason']})")
        st, frf, _, _ = req("GET", f"/api/runs/{rid}/frf", token=VIEW)
        check(len(frf["points"]) >= 3, f"aborted run keeps its points ({len(frf['points'])})")
        st, p, _, _ = req("POST", f"/api/identifications/{rid}/abort", {})
        check(st == 409, "abort of a finished run: 409")
        check(wait_state({"levitating"}, 2)["state"] == "levitating", "rotor still levitating after the abort")

    # rotation
    st, p, _, _ = req("POST", "/api/rig/rotate", {"speed_rpm": 4000})
    check(problem(st, p, 422, "speed_rpm"), f"rotate above the maximum: 422 ({st})")
    st, rot, _, _ = req("POST", "/api/rig/rotate", {"speed_rpm": 300})
    check(st == 202 and rot.get("run_id"), f"rotate 300 r/min: 202 with a rotation run ({st} {rot})")
    if st == 202:
        deadline = time.time() + 60
        run = None
        while time.time() < deadline:
            run = req("GET", f"/api/runs/{rot['run_id']}", token=VIEW)[1]
            if run["status"] != "running":
                break
            time.sleep(0.2)
        m = run["metrics"]
        check(run["status"] == "completed", f"rotation run completed ({run['status']} {run.get('status_detail')})")
        if run["status"] == "completed":
            print(f"  rotation: {m['measured_speed_rpm']:.1f} r/min, sync {m['sync_amplitude_m']}, orbit {m['orbit_peak_m']}")
            check(abs(m["measured_speed_rpm"] - 300) < 9 and m["revolutions"] >= 20, "rotation at speed for 20 turns")
            # closed form: the twin's runout and unbalance through the active gain set's loop at 1x
            gs = req("GET", f"/api/gainsets/{state_gainset()}", token=VIEW)[1]
            f1 = m["measured_speed_rpm"] / 60.0
            p = truth.twin_plant(TWIN["commission"], TWIN["rig_sim_file"], [f1])[0]
            h = truth.controller_frf(gs, f1, TWIN["machine"]["sample_time_s"])
            expect = truth.sync_response(TWIN["rig"], h, p, m["measured_speed_rpm"])
            got = [complex(*m["sync"][e][a]) for e in ("D", "ND") for a in ("x", "y")]
            rel = [abs(abs(g) - abs(x)) / abs(x) for g, x in zip(got, expect)]
            check(all(r < 0.2 for r in rel), "1x amplitude per channel within 20 % of the closed form (" +
                  ", ".join(f"{abs(g) * 1e9:.0f} vs {abs(x) * 1e9:.0f} nm" for g, x in zip(got, expect)) + ")")
            check(run["sample_count"] == m["samples"] and {c["name"] for c in run["channels"]} >= {"i_alpha_d_a", "x_nd_m"},
                  "rotation samples stored (orbit and alpha-beta currents)")
        st, _, _, _ = req("POST", "/api/rig/rotate", {"speed_rpm": 0})
        check(st == 202, "rotation stopped")
        wait_state({"levitating"}, 10)
    # leave a long identification running: the SIGTERM in main() must end it cleanly
    st, started, _, _ = req("POST", "/api/identifications", {"method": "stepped_sine", "f_min_hz": 1, "f_max_hz": 750, "points": 40})
    check(st == 202, "identification running at shutdown")
    if st == 202:
        deadline = time.time() + 30
        while time.time() < deadline and req("GET", f"/api/identifications/{started['run_id']}", token=VIEW)[1]["records_published"] < 2:
            time.sleep(0.05)
        return started["run_id"]
    return None


if __name__ == "__main__":
    sys.exit(main())
