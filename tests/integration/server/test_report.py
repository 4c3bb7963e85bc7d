#!/usr/bin/env python3
"""The commissioning report of the real bc-server: the twin is commissioned over REST (model →
design → simulated lift-up → lift-up on the rig → land), then GET /api/reports/commissioning is
fetched as JSON and as HTML. Every figure of the report equals the value the API gives for that
record; the sections without runs (identification, rotation) say missing; bad query parameters
are problem+json naming the field; two fetches differ only in the generation time. Python
standard library only."""
import os
import re
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import test_process as sp  # noqa: E402  (Server, request, check)

OP, VIEW = sp.OP, sp.VIEW
check = sp.check
REPORT = "/api/reports/commissioning"


def req(method, path, body=None, token=OP):
    return sp.request(method, path, body, token=token)


def leaves(value, path=""):
    """(path, value) of every scalar leaf of a JSON value."""
    if isinstance(value, dict):
        for k, v in value.items():
            yield from leaves(v, f"{path}.{k}" if path else k)
    elif isinstance(value, list):
        for i, v in enumerate(value):
            yield from leaves(v, f"{path}[{i}]")
    else:
        yield path, value


def html_numbers(text):
    """Every number printed in the HTML's text (outside tags), as floats."""
    body = re.sub(r"<style>.*?</style>|<svg.*?</svg>|<[^>]*>", " ", text, flags=re.S)
    return {float(m) for m in re.findall(r"-?\d+(?:\.\d+)?(?:[eE][-+]?\d+)?", body)}


def commission():
    """Model, design, simulated and rig lift-up, land: the ids of what was stored."""
    st, model, _, _ = req("GET", "/api/model", token=VIEW)
    check(st == 200, f"current model ({st})")
    req("POST", "/api/control/take", {})
    st, gs, _, _ = req("POST", "/api/designs", {"method": "lqr", "m_n": 25e-6, "u_max_a": 2.0,
                                                "integral_weight": 1e6, "observer_factor": 4})
    check(st == 201 and gs["stable"], f"LQR designed ({st})")
    st, sim, _, _ = req("POST", "/api/simulations/liftup", {"gainset_id": gs["id"]})
    check(st == 201 and sim.get("run_id"), f"simulated lift-up stored ({st})")
    st, lift, _, _ = req("POST", "/api/rig/liftup", {"gainset_id": gs["id"], "profile": "ramp", "ramp_s": 0.2})
    check(st == 202 and lift.get("run_id"), f"rig lift-up accepted ({st} {lift})")
    s = sp.wait_state({"levitating", "tripped"})
    check(s["state"] == "levitating", f"rotor levitates ({s['state']})")
    start = sp.rig_state()["time_s"]
    sp.wait_until(lambda: sp.rig_state()["time_s"] >= start + 1.0, 120)
    st, _, _, _ = req("POST", "/api/rig/land", {})
    check(st in (200, 202), f"land ({st})")
    sp.wait_state({"landed"})
    run = sp.wait_run(lift["run_id"])
    check(run["status"] == "completed", f"rig lift-up run completed ({run['status']} {run['status_detail']})")
    return model, gs, sim["run_id"], lift["run_id"]


def check_run_section(report, kind, run_id):
    section = report["runs"][kind]
    st, run, _, _ = req("GET", f"/api/runs/{run_id}", token=VIEW)
    check(st == 200 and not section["missing"] and section["run"]["id"] == run_id,
          f"{kind}: the report's run is run {run_id} ({section.get('run', {}).get('id')})")
    if section["missing"]:
        return
    for key in ("kind", "status", "started", "started_ns", "ended", "ended_ns", "gainset_id", "model_id", "software_version"):
        check(section["run"][key] == run[key], f"{kind}: run {key} as the API gives it ({section['run'][key]!r} vs {run[key]!r})")
    got, want = dict(leaves(section["metrics"])), dict(leaves(run["metrics"]))
    check(got == want and len(want) > 5, f"{kind}: every stored metric as the API gives it ({len(want)} figures)")
    st, samples, _, _ = req("GET", f"/api/runs/{run_id}/samples?channels=x_d_m,y_d_m,x_nd_m,y_nd_m&max_points=400", token=VIEW)
    tr = section["traces"]
    same = st == 200 and not tr["missing"] and tr["t_s"] == samples["t_s"] and tr["decimated"] == samples["decimated"] and \
        all(tr.get(k) == samples.get(k) for k in (("min", "max") if samples["decimated"] else ("values",)))
    check(same and len(tr["t_s"]) > 10, f"{kind}: position traces as /api/runs/{run_id}/samples gives them ({len(tr.get('t_s', []))} points)")
    holder = run["metrics"] if kind == "liftup_sim" else run["metrics"].get("liftup", {})
    verdict = section["verdict"]
    check("pass" in holder and verdict["pass"] == holder["pass"] and verdict["requirements"] == holder["requirements"],
          f"{kind}: pass/fail and requirements as stored ({verdict['pass']} vs {holder.get('pass')})")
    return want


def run_checks():
    model, gs, sim_id, lift_id = commission()
    st, report, ctype, _ = req("GET", REPORT + "?format=json", token=VIEW)
    check(st == 200 and ctype.startswith("application/json"), f"report as JSON ({st} {ctype})")
    if st != 200:
        return
    # The model: parameters, provenance, version as GET /api/models/{id}.
    m = report["model"]
    st, api_model, _, _ = req("GET", f"/api/models/{model['id']}", token=VIEW)
    check(not m["missing"] and m["id"] == model["id"], f"model section is the current model {model['id']}")
    for key in ("name", "version", "created", "parameters", "provenance", "parent_id"):
        check(m[key] == api_model[key], f"model {key} as the API gives it")
    check(m["lineage"][-1]["id"] == model["id"], "lineage ends at the report's model")
    # The gain set: as GET /api/gainsets/{id}.
    g = report["gain_set"]
    st, api_gs, _, _ = req("GET", f"/api/gainsets/{gs['id']}", token=VIEW)
    check(not g["missing"] and g["id"] == gs["id"] and g["active"], f"gain set section is the active gain set {gs['id']}")
    for key in ("method", "inputs", "closed_loop_poles", "observer_poles", "verdict", "stable", "model_id", "axial"):
        check(g[key] == api_gs[key], f"gain set {key} as the API gives it")
    check(len(g["activations"]) >= 1 and g["activations"][-1]["actor"] == "op", "the gain set's activation with its actor")
    # Runs: those just made; identification and rotation are missing, not filled in.
    sim_metrics = check_run_section(report, "liftup_sim", sim_id)
    lift_metrics = check_run_section(report, "liftup", lift_id)
    for kind in ("identification", "rotation"):
        s = report["runs"][kind]
        check(s["missing"] is True and "no " + kind in s["reason"] and set(s) == {"missing", "reason", "title"},
              f"{kind}: missing with its reason and nothing else ({s})")
    # Events: the activation, the model seeding; software and configuration digests.
    kinds = {e["kind"] for e in report["events"]["items"]}
    check({"gain_set", "model"} <= kinds, f"campaign events hold gain set and model events ({sorted(kinds)})")
    st, health, _, _ = req("GET", "/api/health", token=None)
    check(report["software"]["version"] == health["version"], "software version as /api/health")
    roles = {f["role"]: f for f in report["software"]["config_files"]}
    check(set(roles) == {"server", "machine", "rig"}, f"three configuration files recorded ({sorted(roles)})")
    import hashlib
    for f in roles.values():
        with open(f["path"], "rb") as fh:
            data = fh.read()
        check(f["sha256"] == hashlib.sha256(data).hexdigest() and f["bytes"] == len(data), f"SHA-256 of {f['path']}")
    # The HTML: self-contained, A4, every figure of the JSON's gain set and runs printed.
    st, _, ctype, raw = req("GET", REPORT, token=VIEW)
    html = raw.decode()
    check(st == 200 and ctype.startswith("text/html"), f"report as HTML by default ({st} {ctype})")
    check("@page" in html and "A4" in html and 'aria-label="z-plane poles"' in html, "HTML has @page A4 rules and an inline SVG pole plot")
    check(html.count('aria-label="rotor positions"') == 2, "HTML plots the rotor positions of both lift-ups")
    check(not re.search(r"<script|<link|src=|href=", html), "HTML loads nothing: no script, link, src or href")
    numbers = html_numbers(html)
    figures = {}
    for source, values in (("liftup_sim", sim_metrics), ("liftup", lift_metrics),
                           ("model.parameters", dict(leaves(api_model["parameters"]))),
                           ("gain_set.verdict", dict(leaves(api_gs["verdict"]))),
                           ("gain_set.axial", dict(leaves(api_gs["axial"]))),
                           ("gain_set.closed_loop_poles", dict(leaves(api_gs["closed_loop_poles"])))):
        for path, v in (values or {}).items():
            if isinstance(v, (int, float)) and not isinstance(v, bool):
                figures[f"{source}.{path}"] = v
    absent = [p for p, v in figures.items() if float(v) not in numbers]
    check(len(figures) > 20 and not absent, f"HTML prints every figure as the API gives it ({len(figures)}; absent {absent[:5]})")
    for kind in ("identification", "rotation"):
        check(re.search(rf'id="run-{kind}".*?Missing: no {kind} run is stored', html, re.S) is not None,
              f"HTML: {kind} section says missing")
    # Deterministic: two fetches differ only in the generation time.
    st2, again, _, _ = req("GET", REPORT + "?format=json", token=VIEW)
    strip = lambda r: {k: v for k, v in r.items() if k not in ("generated", "generated_ns")}  # noqa: E731
    check(st2 == 200 and strip(again) == strip(report), "two JSON fetches differ only in the generation time")
    html2 = req("GET", REPORT + "?format=html", token=VIEW)[3].decode()
    gen = re.compile(r'<p class="generated">[^<]*</p>')
    check(len(gen.findall(html)) == 1 and gen.sub("", html2) == gen.sub("", html),
          "two HTML fetches differ only in the generation time")
    # Explicit selection: runs= replaces the latest of its kind; the ids are checked.
    st, sel, _, _ = req("GET", f"{REPORT}?format=json&runs={sim_id}&gainset_id={gs['id']}&model_id={model['id']}", token=VIEW)
    check(st == 200 and sel["runs"]["liftup_sim"]["selected"] == "runs" and sel["runs"]["liftup"]["selected"] == "latest",
          f"runs= selects the run of its kind ({st})")
    for query, status, field in (("nonsense=1", 400, "nonsense"), ("format=pdf", 422, "format"),
                                 ("model_id=abc", 400, "model_id"), ("gainset_id=0", 422, "gainset_id"),
                                 ("model_id=99999", 404, "model_id"), ("gainset_id=99999", 404, "gainset_id"),
                                 ("runs=1,,2", 400, "runs"), (f"runs={sim_id},{sim_id}", 400, "runs"),
                                 ("runs=99999", 404, "runs"), (f"runs={lift_id},{lift_id + 1000}", 404, "runs")):
        st, p, ctype, _ = req("GET", f"{REPORT}?{query}", token=VIEW)
        check(st == status and ctype.startswith("application/problem+json") and p.get("field") == field,
              f"?{query} → {status} problem naming '{field}' ({st} {p and p.get('field')})")
    others = [r for r in req("GET", "/api/runs?page_size=1000", token=VIEW)[1]["runs"]
              if r["kind"] not in ("liftup_sim", "liftup", "identification", "rotation")]
    if others:  # the landing's touchdown capture, when the loop stored one
        st, p, _, _ = req("GET", f"{REPORT}?runs={others[0]['id']}", token=VIEW)
        check(st == 422 and p.get("field") == "runs" and others[0]["kind"] in p.get("detail", ""),
              f"runs= naming a {others[0]['kind']} run → 422 naming 'runs' ({st} {p})")
    check(req("GET", REPORT, token=None)[0] == 401, "report without a token → 401")
    spec = req("GET", "/api/openapi.json", token=None)[1]
    check(REPORT in spec["paths"], "OpenAPI lists the report")
    identification_checks(gs["id"], lift_id)


def identification_checks(gs_id, first_lift_id):
    """A short identification on the levitating twin: the report's identification section is that run,
    its metrics and FRF diagonal as the API gives them, and the HTML plots the FRF."""
    st, lift, _, _ = req("POST", "/api/rig/liftup", {"gainset_id": gs_id, "profile": "ramp", "ramp_s": 0.2})
    s = sp.wait_state({"levitating", "tripped"})
    check(st == 202 and s["state"] == "levitating", f"lifted again for identification ({st} {s['state']})")
    plan = {"method": "stepped_sine", "inputs": ["x_D", "y_D", "x_ND", "y_ND"], "f_min_hz": 20, "f_max_hz": 300, "points": 4}
    st, started, _, _ = req("POST", "/api/identifications", plan)
    check(st == 202, f"identification started ({st} {started})")
    if st != 202:
        return
    run_id = started["run_id"]
    done = sp.wait_until(lambda: req("GET", f"/api/identifications/{run_id}", token=VIEW)[1].get("status") != "running", 120, 0.2)
    check(done, "identification ended")
    req("POST", "/api/rig/land", {})
    sp.wait_state({"landed"})
    run = sp.wait_run(run_id)
    st, report, _, _ = req("GET", REPORT + "?format=json", token=VIEW)
    section = report["runs"]["identification"]
    check(st == 200 and not section["missing"] and section["run"]["id"] == run_id,
          f"identification section is run {run_id} ({run['status']} {run['status_detail']})")
    if section["missing"]:
        return
    check(section["metrics"] == run["metrics"], "identification: every stored metric as the API gives it")
    check(section["verdict"]["pass"] is None and "no pass/fail requirement" in section["verdict"]["reason"],
          "identification: no stored verdict, and the report says so")
    frf = req("GET", f"/api/runs/{run_id}/frf", token=VIEW)[1]["frf"]
    d = section["frf"]
    check(not d["missing"] and d["frequency_hz"] == frf["frequency_hz"] and len(d["frequency_hz"]) >= 4,
          f"identification: FRF frequencies as the API gives them ({len(d.get('frequency_hz', []))})")
    same = all(d[key][k][i] == frf[key][k][i][i] for key in ("G_magnitude_db", "G_model_magnitude_db", "coherence")
               for k in range(len(frf["frequency_hz"])) for i in range(4))
    check(same, "identification: |G_ii|, model |G_ii| and coherence as the API gives them")
    html = req("GET", REPORT, token=VIEW)[3].decode()
    check('aria-label="FRF magnitude"' in html, "HTML plots the FRF magnitude")
    check(report["runs"]["rotation"]["missing"], "rotation still missing")
    st, p, _, _ = req("GET", f"{REPORT}?runs={first_lift_id},{lift['run_id']}", token=VIEW)
    check(st == 422 and p.get("field") == "runs" and "second liftup run" in p.get("detail", ""),
          f"runs= naming two liftup runs → 422 naming 'runs' ({st} {p and p.get('detail')})")


def main():
    args = sp.parse_server_args()

    def body(server, tmp):
        server.start()
        run_checks()
        check(server.stop() == 0, "SIGTERM: clean exit")

    return sp.run_server_test(args, "bc-report-", body)


if __name__ == "__main__":
    sys.exit(main())
