#!/usr/bin/env python3
"""Runs the paper's experiments on the digital twin and writes the comparison table of docs/paper.md.

Every experiment is one call of the `commission` tool (docs/core.md) in virtual time on the realtime
loop, so the numbers are the same on every run and machine. The preset is config/paper/ (machine.json
with the design defaults, rig-sim.json the twin); the product's own defaults (config/) are run for the
rotation too, because docs/paper.md decides them from the comparison.

usage: reproduce_paper.py --commission build/dev/tools/commission/commission
                          [--config config/paper] [--product-config config] [--out DIR]
                          [--skip-identification] [--study]
Writes DIR/paper_results.json (every number and the command that produced it) and
DIR/paper_comparison.md (the table). --study adds the design sweep of docs/paper.md (slow: minutes).
Exit status: 0 done (the comparison is data, not a verdict), 1 an experiment could not run, 2 usage.
"""
import argparse
import json
import math
import os
import shlex
import subprocess
import sys

# The paper's values (Jaatinen et al., "Control System Commissioning of Fully Levitated Bearingless
# Machine"): where each comes from.
PAPER = {
    "table1": {  # Table 1, measured values (the design uses them)
        "mass_kg": 11.65, "transverse_inertia_kgm2": 0.232, "winding_resistance_ohm": 0.27,
        "winding_inductance_h": 3.27e-3, "a_m": 0.1075, "b_m": 0.1075, "c_m": 0.211, "d_m": 0.211,
        "air_gap_m": 0.6e-3, "current_stiffness_n_per_a": 29.0, "position_stiffness_n_per_m": 672e3,
        "max_input_a": 2.0, "max_output_deviation_m": 25e-6,
    },
    "fig10_steady_rms_a": {"simulated": [2.0, 2.0], "measured": [2.3, 2.4]},  # pole placement, D / ND
    "fig11_steady_rms_a": {"simulated": [2.0, 2.0], "measured": [2.2, 2.3]},  # LQR, D / ND
    "sync_1x_m": {"D": {150: 2.15e-6, 300: 2.1e-6}, "ND": {150: 4.5e-6, 300: 3.2e-6}},  # section 5.2
    "fluctuation_m": 2.5e-6,  # section 5.2, "average fluctuation of the position measurement"
    "ident_band_hz": [1.0, 750.0],  # section 5.1
}
PAPER_OBSERVER_FACTOR = 10  # section 6, Step III
SPEEDS_RPM = [150, 300]
UNBALANCE_SCALE = 100.0
DEFAULT_DECISION_SPEEDS_RPM = [150, 300, 3000]


class ExperimentFailed(Exception):
    pass


class Commission:
    """Runs the tool and keeps each command line (paths as given, relative to the repository)."""

    def __init__(self, binary, repo):
        self.binary = binary
        self.repo = repo

    def __call__(self, *args):
        command = [self.binary, *map(str, args)]
        done = subprocess.run(command, cwd=self.repo, capture_output=True, text=True)
        shown = "commission " + " ".join(shlex.quote(str(a)) for a in args)
        if done.returncode != 0:
            raise ExperimentFailed(f"{shown}: exit {done.returncode}: {done.stderr.strip()}")
        return json.loads(done.stdout), shown


def observer_poles(initial_pole_z, factor, count=12, spread=0.05):
    """`count` real poles `factor` times faster than the paper's initial pole (continuous sense:
    z = z0^factor), spread evenly over ±`spread` because coincident poles cannot be placed robustly
    (the 12-fold pole's estimator gain has condition 8.7e10, docs/core.md)."""
    poles = []
    for i in range(count):
        scale = factor * (1.0 + spread * (i - (count - 1) / 2) / ((count - 1) / 2))
        poles.append(initial_pole_z ** scale)
    return ",".join(f"{p:.12f}" for p in poles)


def preset_integral_weight(repo, config):
    with open(os.path.join(repo, config, "machine.json")) as f:
        return json.load(f)["bryson"]["integral_weight"]["value"]


def end_values(liftup, key):
    return [e[key] for e in liftup["ends"]]


def table1(run, config):
    model, cmd = run("--config", config, "--step", "model")
    parameters = model["parameters"]
    rows = []
    for key, paper in PAPER["table1"].items():
        value = parameters[key] if key in parameters else parameters["bryson"][key]
        if isinstance(value, dict):
            value = value["value"]
        rows.append({"key": key, "paper": paper, "model": value})
    return {"command": cmd, "rows": rows, "reference_numbers": model["reference_numbers"]}


def lift(run, config, plant, *design):
    result, cmd = run("--config", config, "--step", "liftup", "--plant", plant, *design)
    l = result["liftup"]
    return {"command": cmd, "pass": l["pass"], "failures": l["failures"],
            "overshoot_m": end_values(l, "overshoot_m"), "settling_time_s": end_values(l, "settling_time_s"),
            "peak_current_a": end_values(l, "peak_current_a"),
            "steady_rms_current_a": end_values(l, "steady_rms_current_a"),
            "final_error_m": end_values(l, "final_error_m"), "resting_rotor": result["design"]["resting_rotor"]}


def figure9(run, config, initial_pole_z):
    # SB01BD (schur) for the observer: KNV's eigenvector choice moves with the poles' last digits, and
    # near the lift-off limit the overshoot with it (55-91 um at 16x for 8-14 printed digits).
    pp = ["--method", "pole_placement", "--observer-placement", "schur"]
    out = {"pole_placement_10x": {}, "pole_placement_16x": {}, "lqr": {}}
    out["observer_10x_poles"] = observer_poles(initial_pole_z, PAPER_OBSERVER_FACTOR)
    out["observer_16x_poles"] = observer_poles(initial_pole_z, 16)
    for plant in ("design", "twin"):
        out["pole_placement_10x"][plant] = lift(run, config, plant, *pp, "--observer-poles", out["observer_10x_poles"])
        out["pole_placement_16x"][plant] = lift(run, config, plant, *pp, "--observer-poles", out["observer_16x_poles"])
        out["lqr"][plant] = lift(run, config, plant)
    return out


def rotation(run, config, speeds, *design):
    result, cmd = run("--config", config, "--step", "rotate", "--speeds-rpm", ",".join(map(str, speeds)), *design)
    r = result["rotation"]
    if r["status"] != "completed":
        raise ExperimentFailed(f"{cmd}: {r.get('detail')}")
    speeds_out = {}
    for s in r["speeds"]:
        speeds_out[int(s["speed_rpm"])] = {
            "sync_amplitude_m": [e["sync_amplitude_m"] for e in s["ends"]],
            "orbit_peak_m": [e["orbit_peak_m"] for e in s["ends"]],
            "fluctuation_rms_m": s["mean_position_rms_m"],
            "fluctuation_half_peak_to_peak_m": sum(e["position_half_peak_to_peak_m"][a] for e in s["ends"] for a in ("x", "y")) / 4,
            "current_1x_a": [e["current_1x_amplitude_a"] for e in s["ends"]],
            "rms_current_a": [e["rms_current_a"] for e in s["ends"]],
            "mean_current_a": [e["mean_current_a"] for e in s["ends"]],
        }
    return {"command": cmd, "speeds": speeds_out}


def identification(run, config):
    result, cmd = run("--config", config, "--step", "identify")
    ident = result["identification"]
    if ident["status"] != "completed":
        raise ExperimentFailed(f"{cmd}: {ident['status']} {ident.get('detail')}")
    low = [p for p in ident["points"] if p["frequency_hz"] < 10.0]
    return {"command": cmd, "summary": ident["summary"], "rig_time_s": ident["rig_time_s"],
            "below_10_hz_min_coherence": min(p["min_coherence"] for p in low) if low else None,
            "points": ident["points"]}


def study(run, config):
    """Design sweep: sensitivity of each end to runout at 2.5 and 5 Hz (the 1x at 150 and 300 r/min)
    on the design model, with the lift-up verdict on the twin. S_cyl / S_con: in-phase and opposite
    runout at both sensors."""
    rows = []
    designs = [["--integral-weight", f"{w:g}", *o] for w in (1e6, 1e4, 1e3, 300, 100)
               for o in ([], ["--observer-process-noise", "0.01"], ["--observer-factor", "4"])]
    # Bryson's weights off Table 1, at the preset's integral weight
    designs += [["--u-max", "1"], ["--u-max", "0.5"], ["--m-n", "50e-6"], ["--m-n", "12.5e-6"]]
    for design in designs:
        d, _ = run("--config", config, "--step", "design", "--no-axial", "--frequencies", "2.5,5", *design)
        modes = []
        for point in d["radial"]["frequency_responses"]:
            re, im = point["sensitivity"]["re"], point["sensitivity"]["im"]
            s00, s02 = complex(re[0][0], im[0][0]), complex(re[0][2], im[0][2])
            modes.append((s00 + s02, s00 - s02))
        ratio_change = abs((modes[1][1] / modes[1][0]) / (modes[0][1] / modes[0][0]) - 1.0)
        twin = lift(run, config, "twin", *design)
        rows.append({"design": " ".join(design),
                     "cyl_2_5_hz": abs(modes[0][0]), "cyl_5_hz": abs(modes[1][0]),
                     "con_2_5_hz": abs(modes[0][1]), "con_5_hz": abs(modes[1][1]),
                     "con_over_cyl_change": ratio_change,
                     "liftup_pass": twin["pass"], "settling_time_s": max(twin["settling_time_s"])})
    return rows


def twin_variant(repo, config, change, path):
    """The preset's twin with `change(document)` applied, written to `path`."""
    with open(os.path.join(repo, config, "rig-sim.json")) as f:
        document = json.load(f)
    change(document)
    with open(path, "w") as f:
        json.dump(document, f)
    return path


def speed_dependent_sources(run, repo, config, workdir):
    """What the two speed-dependent 1x sources of the twin add at 150 and 300 r/min: the ISO G2.5
    unbalance of config/rig-sim.json in one plane (run at UNBALANCE_SCALE times it, well above the
    sensor noise, and scaled back: the loop is linear), and the D-end torque-winding cross-coupling at
    the loader's limits (0 and 2 times the physical value)."""
    with open(os.path.join(repo, config, "rig-sim.json")) as f:
        nominal = json.load(f)["unbalance"]["nd_kg_m"]["value"]

    def unbalance_only(d):
        for key in ("runout_1x_d_m", "runout_1x_nd_m", "runout_2x_d_m", "runout_2x_nd_m"):
            d["sensors"][key]["value"] = 0.0
        d["unbalance"]["d_kg_m"]["value"] = 0.0
        d["unbalance"]["nd_kg_m"]["value"] = nominal * UNBALANCE_SCALE
    out = {"unbalance_nd_kg_m": nominal, "unbalance_scale": UNBALANCE_SCALE, "unbalance": None, "cross_coupling": {}}
    path = twin_variant(repo, config, unbalance_only, os.path.join(workdir, "rig-sim-unbalance.json"))
    out["unbalance"] = rotation(run, config, SPEEDS_RPM, "--rig-sim", path)
    for factor in (0.0, 2.0):
        def coupling(d, factor=factor):
            d["motor"]["cross_coupling_factor_d"]["value"] = factor
        path = twin_variant(repo, config, coupling, os.path.join(workdir, f"rig-sim-coupling-{factor:g}.json"))
        out["cross_coupling"][f"{factor:g}"] = rotation(run, config, SPEEDS_RPM, "--rig-sim", path)
    return out


def um(v):
    return f"{v * 1e6:.2f}"


def pct(value, paper):
    return f"{(value / paper - 1.0) * 100.0:+.0f} %"


def comparison_table(res):
    rows = []
    mismatched = [r["key"] for r in res["table1"]["rows"] if not math.isclose(r["model"], r["paper"], rel_tol=1e-12)]
    rows.append(("Table 1", f"{len(res['table1']['rows'])} parameters the design uses", "Table 1 (measured)",
                 "the same" if not mismatched else "differs: " + ", ".join(mismatched), "none"))
    f9 = res["figure9"]
    pp10, pp16, lqr = f9["pole_placement_10x"], f9["pole_placement_16x"], f9["lqr"]
    rows.append(("Fig. 9", "pole placement (all poles at z0), observer 10x: lifts?", "yes",
                 f"no (design model and twin: resting-rotor gain {pp10['design']['resting_rotor']['max_real']:.2f} > 1)", "see Fig. 9"))
    for plant, name in (("design", "a/c simulated"), ("twin", "b/d measured")):
        rows.append(("Fig. 9 " + name, "overshoot D / ND, pole placement (observer 16x) vs LQR",
                     "PP higher", f"{um(pp16[plant]['overshoot_m'][0])} / {um(pp16[plant]['overshoot_m'][1])} vs "
                     f"{um(lqr[plant]['overshoot_m'][0])} / {um(lqr[plant]['overshoot_m'][1])} µm",
                     "PP higher" if min(pp16[plant]["overshoot_m"]) > max(lqr[plant]["overshoot_m"]) else "not higher"))
    for fig, key, ctrl in (("Fig. 10", "fig10_steady_rms_a", pp16), ("Fig. 11", "fig11_steady_rms_a", lqr)):
        paper = PAPER[key]
        sim, meas = ctrl["design"]["steady_rms_current_a"], ctrl["twin"]["steady_rms_current_a"]
        rows.append((fig, "steady RMS current D / ND, simulated (design model)",
                     f"{paper['simulated'][0]:.1f} / {paper['simulated'][1]:.1f} A", f"{sim[0]:.2f} / {sim[1]:.2f} A",
                     f"{sim[0] - paper['simulated'][0]:+.2f} / {sim[1] - paper['simulated'][1]:+.2f} A"))
        rows.append((fig, "steady RMS current D / ND, measured (twin)",
                     f"{paper['measured'][0]:.1f} / {paper['measured'][1]:.1f} A", f"{meas[0]:.2f} / {meas[1]:.2f} A",
                     f"{meas[0] - paper['measured'][0]:+.2f} / {meas[1] - paper['measured'][1]:+.2f} A"))
    if "figure12" in res:
        s = res["figure12"]["summary"]
        rows.append(("Fig. 12", "first flexible mode in 1–750 Hz, above the rigid model", "shown (value not in the text)",
                     f"{s['mode_frequency_hz']:.1f} Hz, ζ {s['mode_damping_ratio']:.4f}, {s['mode_peak_over_rigid_db']:.1f} dB over the rigid model", "—"))
        rows.append(("Fig. 12", "identified vs rigid model, 10 Hz to half the mode", "matches closely",
                     f"within {s['rigid_band_max_deviation_db']:.2f} dB", "—"))
        rows.append(("Fig. 12", "uncertainty below 10 Hz", "visible",
                     f"relative σ of the identified gain ≤ {s['below_10_hz_max_relative_std']:.4f}, coherence ≥ {res['figure12']['below_10_hz_min_coherence']:.3f}",
                     "none: the twin has no DC-area inverter limits"))
    rot = res["rotation_preset"]["speeds"]
    for i, end in enumerate(("D", "ND")):
        for rpm in SPEEDS_RPM:
            paper = PAPER["sync_1x_m"][end][rpm]
            v = rot[rpm]["sync_amplitude_m"][i]
            rows.append(("§5.2, Figs. 13–14", f"1x orbit {end} at {rpm} r/min", f"{um(paper)} µm", f"{um(v)} µm", pct(v, paper)))
    for rpm in SPEEDS_RPM:
        v, h = rot[rpm]["fluctuation_rms_m"], rot[rpm]["fluctuation_half_peak_to_peak_m"]
        rows.append(("§5.2", f"average position fluctuation at {rpm} r/min: RMS (half peak-to-peak)",
                     f"{um(PAPER['fluctuation_m'])} µm", f"{um(v)} ({um(h)}) µm",
                     f"{pct(v, PAPER['fluctuation_m'])} ({pct(h, PAPER['fluctuation_m'])})"))
    lines = ["| figure | quantity | paper | twin (config/paper) | difference |", "|---|---|---|---|---|"]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    prod = res["rotation_product"]["speeds"]
    pre = res["rotation_product_weak_integral"]["speeds"]
    lines += ["", "Product twin (config/rig-sim.json: runout 2.0 / 3.0 µm):", "",
              "| speed | product design (w_I = 1e6): 1x orbit D / ND | 1x current D / ND | preset's w_I = "
              f"{res['preset_integral_weight']:g}: 1x orbit D / ND | 1x current D / ND |",
              "|---|---|---|---|---|"]
    for rpm in DEFAULT_DECISION_SPEEDS_RPM:
        a, b = prod[rpm], pre[rpm]
        lines.append(f"| {rpm} r/min | {um(a['sync_amplitude_m'][0])} / {um(a['sync_amplitude_m'][1])} µm | "
                     f"{a['current_1x_a'][0]:.3f} / {a['current_1x_a'][1]:.3f} A | "
                     f"{um(b['sync_amplitude_m'][0])} / {um(b['sync_amplitude_m'][1])} µm | "
                     f"{b['current_1x_a'][0]:.3f} / {b['current_1x_a'][1]:.3f} A |")
    if "study" in res:
        lines += ["", "| design (preset otherwise) | cyl. S 2.5 / 5 Hz | con. S 2.5 / 5 Hz | S_con/S_cyl change | lift-up on the twin |",
                  "|---|---|---|---|---|"]
        for r in res["study"]:
            lines.append(f"| {r['design']} | {r['cyl_2_5_hz']:.3f} / {r['cyl_5_hz']:.3f} | {r['con_2_5_hz']:.3f} / {r['con_5_hz']:.3f} | "
                         f"{r['con_over_cyl_change'] * 100:.1f} % | {'passes' if r['liftup_pass'] else 'fails'} (settles {r['settling_time_s']:.3f} s) |")
    if "speed_dependent_sources" in res:
        src = res["speed_dependent_sources"]
        u = src["unbalance"]["speeds"]
        nd150, nd300 = (u[rpm]["sync_amplitude_m"][1] / src["unbalance_scale"] for rpm in SPEEDS_RPM)
        paper = PAPER["sync_1x_m"]["ND"]
        # opposing the runout's share, an unbalance response growing with the square of the speed must
        # be (4.5 - 3.2) / (4 - 1) at 150 r/min to take 1.3 um off between the speeds
        needed = (paper[150] - paper[300]) / 3.0
        lines += ["", f"ND-plane unbalance {src['unbalance_nd_kg_m']:g} kg·m (ISO G2.5): 1x at the ND sensor "
                      f"{nd150 * 1e9:.2f} nm at 150 r/min, {nd300 * 1e9:.2f} nm at 300 r/min; the paper's ND drop needs "
                      f"{um(needed)} µm at 150 r/min, {needed / nd150:.0f} times as much."]
        c0, c2 = src["cross_coupling"]["0"]["speeds"], src["cross_coupling"]["2"]["speeds"]
        change = max(abs(c2[r]["sync_amplitude_m"][i] / c0[r]["sync_amplitude_m"][i] - 1) for r in SPEEDS_RPM for i in (0, 1))
        lines += [f"D-end torque-winding cross-coupling 0 → 2 times the physical value: the 1x orbit changes by at most {change * 100:.2f} %."]
    return "\n".join(lines) + "\n"


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--commission", required=True, help="the built commission tool")
    parser.add_argument("--repo", default=os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))
    parser.add_argument("--config", default="config/paper", help="the preset (relative to --repo)")
    parser.add_argument("--product-config", default="config")
    parser.add_argument("--out", default=".", help="directory for paper_results.json and paper_comparison.md")
    parser.add_argument("--skip-identification", action="store_true", help="leave out Fig. 12 (the slowest part)")
    parser.add_argument("--study", action="store_true", help="add the design sweep (minutes)")
    args = parser.parse_args()
    run = Commission(os.path.abspath(args.commission), os.path.abspath(args.repo))
    os.makedirs(args.out, exist_ok=True)
    try:
        res = {"table1": table1(run, args.config)}
        z0 = res["table1"]["reference_numbers"]["paper_initial_pole_z"]
        res["figure9"] = figure9(run, args.config, z0)
        if not args.skip_identification:
            res["figure12"] = identification(run, args.config)
        res["rotation_preset"] = rotation(run, args.config, SPEEDS_RPM)
        # The product's defaults against the preset's integral weight, both on the product's twin.
        res["rotation_product"] = rotation(run, args.product_config, DEFAULT_DECISION_SPEEDS_RPM)
        res["preset_integral_weight"] = preset_integral_weight(args.repo, args.config)
        weak = ["--integral-weight", str(res["preset_integral_weight"])]
        res["rotation_product_weak_integral"] = rotation(run, args.product_config, DEFAULT_DECISION_SPEEDS_RPM, *weak)
        if args.study:
            res["study"] = study(run, args.config)
            res["speed_dependent_sources"] = speed_dependent_sources(run, run.repo, args.config, os.path.abspath(args.out))
    except ExperimentFailed as e:
        print(f"reproduce_paper: {e}", file=sys.stderr)
        return 1
    res["paper"] = PAPER
    with open(os.path.join(args.out, "paper_results.json"), "w") as f:
        json.dump(res, f, indent=1, default=str)
    table = comparison_table(res)
    with open(os.path.join(args.out, "paper_comparison.md"), "w") as f:
        f.write(table)
    print(table, end="")
    return 0


if __name__ == "__main__":
    sys.exit(main())
