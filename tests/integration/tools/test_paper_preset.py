#!/usr/bin/env python3
"""The paper preset against the paper (docs/paper.md): runs tools/paper/reproduce_paper.py with the
built commission tool and checks every figure's claim in docs/paper.md against the paper's values.

usage: test_paper_preset.py --commission PATH --repo DIR
"""
import argparse
import json
import math
import os
import subprocess
import sys
import tempfile

FAILURES = []


def check(condition, what):
    print(("ok   " if condition else "FAIL ") + what)
    if not condition:
        FAILURES.append(what)


def within(value, paper, fraction):
    return abs(value / paper - 1.0) <= fraction


def leaves(document, prefix=""):
    """{dotted key: entry} of a config document; an entry is an object with a "value" (or a comment)."""
    out = {}
    for key, entry in document.items():
        name = prefix + key
        if isinstance(entry, dict) and "value" not in entry:
            out.update(leaves(entry, name + "."))
        else:
            out[name] = entry
    return out


def preset_differs_only_where_documented(repo):
    """The preset is the product's configuration with a few documented changes, so a change to the
    product's machine or twin shows here until the preset follows it."""
    allowed = {
        "machine.json": {"description", "bryson.description", "bryson.integral_weight", "bryson.observer_speed_factor"},
        "rig-sim.json": {"_format", "sensors.runout_1x_d_m", "sensors.runout_1x_d_phase_rad", "sensors.runout_1x_nd_m",
                         "sensors.runout_1x_nd_phase_rad", "sensors.zero_offset_y_d_m", "sensors.zero_offset_y_nd_m"},
    }
    for name, keys in allowed.items():
        with open(os.path.join(repo, "config", name)) as f:
            product = leaves(json.load(f))
        with open(os.path.join(repo, "config", "paper", name)) as f:
            preset = leaves(json.load(f))
        check(set(product) == set(preset), f"config/paper/{name} has the keys of config/{name}")
        differing = {k for k in product if k in preset and product[k] != preset[k]}
        check(differing <= keys, f"config/paper/{name} differs from config/{name} only in {sorted(keys)} "
                                 f"(also: {sorted(differing - keys)})")


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--commission", required=True)
    parser.add_argument("--repo", required=True)
    args = parser.parse_args()
    preset_differs_only_where_documented(args.repo)

    with tempfile.TemporaryDirectory() as out:
        done = subprocess.run([sys.executable, os.path.join(args.repo, "tools", "paper", "reproduce_paper.py"),
                               "--commission", args.commission, "--repo", args.repo, "--out", out],
                              capture_output=True, text=True)
        print(done.stdout)
        if done.returncode != 0:
            print(done.stderr)
            check(False, "reproduce_paper.py ran every experiment")
            return 1
        with open(os.path.join(out, "paper_results.json")) as f:
            res = json.load(f)

    # Table 1: the model is the paper's machine.
    for row in res["table1"]["rows"]:
        check(math.isclose(row["model"], row["paper"], rel_tol=1e-12), f"Table 1 {row['key']} = {row['paper']}")

    # Fig. 9: the paper's pole with its 10x observer cannot leave the backup bearings (the resting-rotor
    # gain says so before the run); from 16x it lifts and overshoots more than the LQR.
    f9 = res["figure9"]
    for plant in ("design", "twin"):
        pp10, pp16, lqr = f9["pole_placement_10x"][plant], f9["pole_placement_16x"][plant], f9["lqr"][plant]
        check(pp10["resting_rotor"]["runs_away"] and not pp10["pass"],
              f"Fig. 9 {plant}: 16-fold pole + 10x observer: resting-rotor gain {pp10['resting_rotor']['max_real']:.2f} > 1 and no lift-up")
        check(not pp16["resting_rotor"]["runs_away"] and pp16["pass"],
              f"Fig. 9 {plant}: 16-fold pole + 16x observer: gain {pp16['resting_rotor']['max_real']:.2f} < 1, lift-up meets the requirements")
        check(lqr["pass"], f"Fig. 9 {plant}: the preset's LQR lift-up meets the requirements")
        check(min(pp16["overshoot_m"]) > max(lqr["overshoot_m"]),
              f"Fig. 9 {plant}: pole placement overshoots more than LQR at both ends "
              f"({pp16['overshoot_m']} vs {lqr['overshoot_m']} m)")

    # Figs. 10-11: simulated 2 A; measured 2.2 / 2.3 A with the LQR. Pole placement shares the static
    # current on the twin (docs/paper.md: the paper's +0.1 A would be current ripple the twin lacks).
    for ctrl, fig in (("pole_placement_16x", "fig10_steady_rms_a"), ("lqr", "fig11_steady_rms_a")):
        sim = f9[ctrl]["design"]["steady_rms_current_a"]
        meas = f9[ctrl]["twin"]["steady_rms_current_a"]
        for i, end in enumerate(("D", "ND")):
            check(abs(sim[i] - res["paper"][fig]["simulated"][i]) <= 0.1,
                  f"{fig} simulated {end}: {sim[i]:.3f} A within 0.1 A of {res['paper'][fig]['simulated'][i]} A")
            measured = res["paper"]["fig11_steady_rms_a"]["measured"][i]
            check(abs(meas[i] - measured) <= 0.1, f"{fig} measured {end}: {meas[i]:.3f} A within 0.1 A of the LQR's {measured} A")

    # Fig. 12: a flexible mode above the rigid model inside 1-750 Hz; the rigid part matches the model.
    s = res["figure12"]["summary"]
    check(s["mode_found"] and 500.0 < s["mode_frequency_hz"] < 700.0,
          f"Fig. 12: first flexible mode found at {s['mode_frequency_hz']:.1f} Hz (the twin's 587 Hz mode)")
    check(s["mode_peak_over_rigid_db"] is not None and s["mode_peak_over_rigid_db"] > 10.0,
          f"Fig. 12: its peak stands {s['mode_peak_over_rigid_db']} dB above the rigid model")
    check(s["rigid_band_max_deviation_db"] < 1.5, f"Fig. 12: 10 Hz to half the mode within {s['rigid_band_max_deviation_db']:.2f} dB of the rigid model")

    # Section 5.2: the D-end 1x orbit within 10 % of the paper at both speeds; the ND end within 10 %
    # of the paper's mean over both speeds, because a linear loop scales both ends' 1x alike between
    # the speeds and the paper's ND falls by 29 % while its D end holds.
    paper_1x = res["paper"]["sync_1x_m"]
    rot = res["rotation_preset"]["speeds"]
    nd_mean = (paper_1x["ND"]["150"] + paper_1x["ND"]["300"]) / 2.0
    for rpm in ("150", "300"):
        d, nd = rot[rpm]["sync_amplitude_m"]
        check(within(d, paper_1x["D"][rpm], 0.10), f"5.2 D 1x at {rpm} r/min {d * 1e6:.3f} um within 10 % of {paper_1x['D'][rpm] * 1e6} um")
        check(within(nd, nd_mean, 0.10), f"5.2 ND 1x at {rpm} r/min {nd * 1e6:.3f} um within 10 % of the paper's mean {nd_mean * 1e6:.3f} um")
    ratio_d = rot["300"]["sync_amplitude_m"][0] / rot["150"]["sync_amplitude_m"][0]
    ratio_nd = rot["300"]["sync_amplitude_m"][1] / rot["150"]["sync_amplitude_m"][1]
    check(abs(ratio_nd / ratio_d - 1.0) < 0.03, f"5.2 both ends change alike from 150 to 300 r/min ({ratio_d:.3f}, {ratio_nd:.3f})")
    # The twin's fluctuation is its 1x orbit, the 2x ovality and the sensor noise (Parseval), and
    # 12-20 % below the paper's 2.5 um.
    with open(os.path.join(args.repo, "config", "paper", "rig-sim.json")) as f:
        sensors = json.load(f)["sensors"]
    noise, ovality = sensors["radial_noise_m"]["value"], [sensors["runout_2x_d_m"]["value"], sensors["runout_2x_nd_m"]["value"]]
    for rpm in ("150", "300"):
        sync = rot[rpm]["sync_amplitude_m"]
        expected = math.sqrt(sum(a * a / 2 + o * o / 2 for a, o in zip(sync, ovality)) / 2 + noise * noise)
        v = rot[rpm]["fluctuation_rms_m"]
        check(within(v, expected, 0.05), f"5.2 fluctuation at {rpm} r/min {v * 1e6:.3f} um = 1x + 2x + noise {expected * 1e6:.3f} um (5 %)")
        check(0.75 * 2.5e-6 <= v <= 0.9 * 2.5e-6, f"5.2 fluctuation at {rpm} r/min 10-25 % below the paper's 2.5 um")

    # The product default: on the product's twin its strong integral action gives both the smaller
    # 1x orbit and the smaller 1x current at 150 and 300 r/min; at 3000 r/min the weight barely matters.
    strong, weak = res["rotation_product"]["speeds"], res["rotation_product_weak_integral"]["speeds"]
    for rpm in ("150", "300"):
        for i, end in enumerate(("D", "ND")):
            check(strong[rpm]["sync_amplitude_m"][i] < 0.2 * weak[rpm]["sync_amplitude_m"][i],
                  f"default at {rpm} r/min {end}: 1x orbit {strong[rpm]['sync_amplitude_m'][i] * 1e6:.3f} um < 1/5 of the weak integral's")
            check(strong[rpm]["current_1x_a"][i] < weak[rpm]["current_1x_a"][i],
                  f"default at {rpm} r/min {end}: 1x current {strong[rpm]['current_1x_a'][i]:.3f} A < weak integral's {weak[rpm]['current_1x_a'][i]:.3f} A")
    for i, end in enumerate(("D", "ND")):
        check(within(strong["3000"]["current_1x_a"][i], weak["3000"]["current_1x_a"][i], 0.2),
              f"default at 3000 r/min {end}: 1x current within 20 % of the weak integral's")

    print(f"{len(FAILURES)} failed")
    return 1 if FAILURES else 0


if __name__ == "__main__":
    sys.exit(main())
