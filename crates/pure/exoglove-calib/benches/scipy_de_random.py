# scipy differential_evolution on the first joints of a random-joints file, against
# `exoglove calibrate FILE --json` on the whole file, in one run (README, Calibration: Speed).
#   cargo bench -p exoglove-calib --bench random_joints -- --seed 1 --write /tmp/j.toml
#   python3 -m venv /tmp/v && /tmp/v/bin/pip install numpy scipy
#   /tmp/v/bin/python crates/pure/exoglove-calib/benches/scipy_de_random.py /tmp/j.toml target/release/exoglove [N]
# Same objective and settings as scipy_de.py: E_max in deg, the relations and Eqs 7-10
# as a penalty, tol=1e-10, polish=True, seed=1; h inside the joint's bounds.
import json, math, subprocess, sys, time, tomllib
import numpy as np
from scipy.optimize import differential_evolution

sys.path.insert(0, __file__.rsplit("/", 1)[0])
from scipy_de import model_emax, violation  # noqa: E402

path, exoglove = sys.argv[1], sys.argv[2]
n = int(sys.argv[3]) if len(sys.argv) > 3 else 10
joints = tomllib.load(open(path, "rb"))["joint"]


def run_exoglove():
    """One run of exoglove on the whole file: (wall s, stdout)."""
    t0 = time.perf_counter()
    out = subprocess.run([exoglove, "calibrate", path, "--json"], capture_output=True, check=True).stdout
    return time.perf_counter() - t0, out


# exoglove on the whole file is timed before every scipy joint and once more
# at the end, and its median is used: this kind of shared machine changes
# speed by half from minute to minute, and interleaving exposes both to the
# same minutes.
wall, out = run_exoglove()
walls = [wall]
ours = {j["name"]: j for j in json.loads(out)["joints"]}

idx = {"h1": 0, "h2": 1, "h3": 2, "h4": 3}
de_s, worst = 0.0, 0.0
for k, j in enumerate(joints[:n]):
    if k > 0:
        walls.append(run_exoglove()[0])
    l1 = j["l1_mm"]
    post = [(p["theta_deg"], p["alpha_deg"][0]) for p in j["posture"]]
    bounds = [tuple(j["bounds_mm"][f"h{k + 1}"]) for k in range(4)]
    rel = [tuple(idx[x.strip()] for x in r.split("<")) for r in j["relations"]]
    f = lambda h: model_emax(h, l1, post) + 1e3 * violation(h, l1, rel)
    t = time.perf_counter()
    r = differential_evolution(f, bounds, tol=1e-10, polish=True, seed=1, maxiter=5000)
    dt = time.perf_counter() - t
    de_s += dt
    e = model_emax(r.x, l1, post)
    mine = ours[j["name"]]["e_max_deg"]
    worst = max(worst, mine - e)
    print(f"{j['name']}: scipy E_max {e:.6f} deg (violation {violation(r.x, l1, rel):.1e}, "
          f"{r.nfev} evaluations, {dt:.2f} s); exoglove {mine:.6f} deg")
walls.append(run_exoglove()[0])
walls.sort()
ours_s = walls[len(walls) // 2]
per_joint_ours = ours_s / len(joints)
print(f"exoglove calibrate: {len(joints)} joints in {ours_s:.3f} s wall (median of {len(walls)} runs, "
      f"{walls[0]:.3f}-{walls[-1]:.3f} s), {per_joint_ours * 1e6:.0f} us per joint")
print(f"scipy differential_evolution: {n} joints, {de_s / n:.2f} s per joint")
print(f"ratio: {de_s / n / per_joint_ours:.0f} times the time per joint; "
      f"exoglove above scipy by at most {max(worst, 0.0):.2e} deg")
