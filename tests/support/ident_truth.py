"""Independent truths for the server's identification tests (Python standard library only).

- `write_twin_config`: the configuration the test starts the server with: the repository's config/
  with the twin's rigid-body data (mass, inertias, bearing and sensor planes) set to the model's
  (machine.json), because force-to-displacement FRFs determine only K/m and the fit holds the
  model's mass (docs/ident.md).
- `twin_plant`: the twin's linearised plant for that rig-sim file as the loop sees it, from
  `commission --step twin-frf` (the twin's own step, never the identification's model or prior);
  `closed_form_plant`: the same from the twin's parameters by modal superposition with a
  first-order current loop, which checks the CLI where the current loop's lag is small.
- `controller_frf`, `input_sensitivity`, `output_sensitivity`: a gain set's controller as the loop
  runs it (docs/ident.md, rt/ident/retune.hpp), for the expected ISO 14839-3 peak and the expected
  1x response to the sensors' runout and the unbalance.
"""
import cmath
import copy
import json
import math
import os
import shutil
import subprocess


# --- small complex linear algebra ---------------------------------------------------------------
def zeros(r, c):
    return [[0j] * c for _ in range(r)]


def eye(n):
    m = zeros(n, n)
    for i in range(n):
        m[i][i] = 1 + 0j
    return m


def matmul(a, b):
    return [[sum(a[i][k] * b[k][j] for k in range(len(b))) for j in range(len(b[0]))] for i in range(len(a))]


def sub(a, b):
    return [[a[i][j] - b[i][j] for j in range(len(a[0]))] for i in range(len(a))]


def scale(s, a):
    return [[s * v for v in row] for row in a]


def solve(a, b):
    """X with A·X = B (Gaussian elimination, partial pivoting)."""
    n = len(a)
    m = [list(a[i]) + list(b[i]) for i in range(n)]
    for col in range(n):
        piv = max(range(col, n), key=lambda r: abs(m[r][col]))
        m[col], m[piv] = m[piv], m[col]
        if abs(m[col][col]) == 0:
            raise ZeroDivisionError("singular matrix")
        for r in range(n):
            if r != col:
                f = m[r][col] / m[col][col]
                if f != 0:
                    m[r] = [x - f * y for x, y in zip(m[r], m[col])]
    return [[m[i][n + j] / m[i][i] for j in range(len(b[0]))] for i in range(n)]


def inv(a):
    return solve(a, eye(len(a)))


# --- configuration ------------------------------------------------------------------------------
def load_values(path):
    """{group: {key: value}} of a config file whose parameters are {"value": .., "source": ..}."""
    with open(path) as f:
        d = json.load(f)
    out = {}
    for g, body in d.items():
        if g.startswith("_") or not isinstance(body, dict):
            continue
        out[g] = {k: v["value"] for k, v in body.items() if isinstance(v, dict) and "value" in v}
    return out


def write_twin_config(repo, tmp):
    """Copies repo/config to tmp/config with the twin's rigid-body data equal to the model's.
    Returns (config_dir, rig_sim_values, machine_values)."""
    src = os.path.join(repo, "config")
    dst = os.path.join(tmp, "config")
    if os.path.exists(dst):
        shutil.rmtree(dst)
    shutil.copytree(src, dst)
    with open(os.path.join(dst, "machine.json")) as f:
        flat = {k: v["value"] for k, v in json.load(f).items() if isinstance(v, dict) and "value" in v}
    path = os.path.join(dst, "rig-sim.json")
    with open(path) as f:
        rig = json.load(f)
    rotor = rig["rotor"]
    for key, value in (("mass_kg", flat["mass_kg"]), ("transverse_inertia_kgm2", flat["transverse_inertia_kgm2"]),
                       ("polar_inertia_kgm2", flat["polar_inertia_kgm2"]), ("bearing_d_z_m", -flat["a_m"]),
                       ("bearing_nd_z_m", flat["b_m"]), ("sensor_d_z_m", -flat["c_m"]), ("sensor_nd_z_m", flat["d_m"])):
        rotor[key]["value"] = value
        rotor[key]["source"] = "the model's (machine.json), set by the identification test: the fit holds it fixed"
    with open(path, "w") as f:
        json.dump(rig, f, indent=1)
    return dst, load_values(path), flat


# --- the twin's plant ---------------------------------------------------------------------------
def twin_plant(commission, rig_sim_file, frequencies_hz):
    """[f][4][4] complex: the twin's linearised plant as the loop sees it (commission --step twin-frf)."""
    out = subprocess.run([commission, "--step", "twin-frf", "--rig-sim", rig_sim_file,
                          "--frequencies", ",".join(repr(float(f)) for f in frequencies_hz)],
                         capture_output=True, text=True, check=True)
    g = json.loads(out.stdout)["G"]
    return [[[complex(*g[k][i][j]) for j in range(4)] for i in range(4)] for k in range(len(frequencies_hz))]


def closed_form_plant(rig, f_hz):
    """4x4 complex plant by modal superposition: per plane (x: x, α_y, η_x; y alike) at standstill,
    M ξ̈ + D ξ̇ + (K_g − Σ K_x t tᵀ) ξ = Σ t K_i i with t = [1, z_b, φ_b], y_s = [1, z_s, φ_s]·ξ, a
    first-order current loop at the drives' design bandwidth, and the loop's staging e^{−jωT}."""
    r, b, d = rig["rotor"], rig["bending"], rig["levitation_drive"]
    w = 2 * math.pi * f_hz
    s = 1j * w
    wf = 2 * math.pi * b["frequency_hz"]
    ends = [(r["bearing_d_z_m"], r["sensor_d_z_m"], b["shape_bearing_d"], b["shape_sensor_d"],
             rig["bearing_d"]["position_stiffness_n_per_m"], rig["bearing_d"]["current_stiffness_n_per_a"]),
            (r["bearing_nd_z_m"], r["sensor_nd_z_m"], b["shape_bearing_nd"], b["shape_sensor_nd"],
             rig["bearing_nd"]["position_stiffness_n_per_m"], rig["bearing_nd"]["current_stiffness_n_per_a"])]
    m = [r["mass_kg"], r["transverse_inertia_kgm2"], 1.0]
    dyn = zeros(3, 3)
    for i in range(3):
        dyn[i][i] = m[i] * s * s
    dyn[2][2] += 2 * b["damping_ratio"] * wf * s + wf * wf
    force = zeros(3, 2)
    for e, (zb, _, pb, _, kx, ki) in enumerate(ends):
        t = [1.0, zb, pb]
        for i in range(3):
            for j in range(3):
                dyn[i][j] -= kx * t[i] * t[j]
            force[i][e] = t[i] * ki
    xi = solve(dyn, force)   # 3x2: displacement per ampere
    actuator = 1.0 / (1.0 + s / (2 * math.pi * d["current_loop_bandwidth_hz"]))
    staging = cmath.exp(-s * rig["simulation"]["cycle_time_s"])
    plane = zeros(2, 2)
    for o, (_, zs, _, ps, _, _) in enumerate(ends):
        for e in range(2):
            plane[o][e] = (xi[0][e] + zs * xi[1][e] + ps * xi[2][e]) * actuator * staging
    g = zeros(4, 4)
    for o in range(2):
        for e in range(2):
            g[2 * o][2 * e] = g[2 * o + 1][2 * e + 1] = plane[o][e]
    return g


# --- a gain set's controller --------------------------------------------------------------------
def controller_frf(gainset, f_hz, ts):
    """H(z) = z·C_c (zI − A_c)⁻¹ B_c, A_c = [Φ − ΓK − LC, −ΓK_I; 0, I], B_c = [L; g I], C_c = [−K, −K_I]:
    u = H·y_m, the loop's controller (rt/ident/retune.hpp)."""
    phi, gam, c, k, ki, l = (gainset[n] for n in ("Phi", "Gamma", "C", "K", "K_I", "L"))
    g = gainset.get("integrator_gain_s", 1.0)
    n = len(phi)
    a = zeros(n + 4, n + 4)
    for i in range(n):
        for j in range(n):
            a[i][j] = phi[i][j] - sum(gam[i][m] * k[m][j] for m in range(4)) - sum(l[i][m] * c[m][j] for m in range(4))
        for j in range(4):
            a[i][n + j] = -sum(gam[i][m] * ki[m][j] for m in range(4))
    for j in range(4):
        a[n + j][n + j] = 1.0
    bc = zeros(n + 4, 4)
    for i in range(n):
        for j in range(4):
            bc[i][j] = l[i][j]
    for j in range(4):
        bc[n + j][j] = g
    cc = [[-k[i][j] for j in range(n)] + [-ki[i][j] for j in range(4)] for i in range(4)]
    z = cmath.exp(1j * 2 * math.pi * f_hz * ts)
    x = solve(sub(scale(z, eye(n + 4)), a), bc)
    return scale(z, matmul(cc, x))


def input_sensitivity(h, p):
    """S_i = (I − H·P)⁻¹."""
    return inv(sub(eye(4), matmul(h, p)))


def output_sensitivity(h, p):
    """S_o = (I − P·H)⁻¹: y_m = S_o·(runout + P·d) for a runout on the sensors and d at the inputs."""
    return inv(sub(eye(4), matmul(p, h)))


def sync_response(rig, h, p, speed_rpm):
    """The 1x coefficient per sensor channel (lock-in on the rotor angle, X = (2/N)Σx·e^{−jθ}) from the
    twin's runout of the sensor targets and its unbalance, through the closed loop at standstill."""
    sens, unb = rig["sensors"], rig["unbalance"]
    omega = speed_rpm * 2 * math.pi / 60.0
    runout = []
    for end in ("d", "nd"):
        r = sens[f"runout_1x_{end}_m"] * cmath.exp(1j * sens[f"runout_1x_{end}_phase_rad"])
        runout += [r, -1j * r]   # x = r·cos(θ + φ), y = r·sin(θ + φ)
    d = []
    for end, bearing in (("d", "bearing_d"), ("nd", "bearing_nd")):
        f = unb[f"{end}_kg_m"] * omega * omega * cmath.exp(1j * unb[f"{end}_phase_rad"])
        d += [f / rig[bearing]["current_stiffness_n_per_a"], -1j * f / rig[bearing]["current_stiffness_n_per_a"]]
    w = [runout[i] + sum(p[i][j] * d[j] for j in range(4)) for i in range(4)]
    so = output_sensitivity(h, p)
    return [sum(so[i][j] * w[j] for j in range(4)) for i in range(4)]
