# scipy differential_evolution on the paper's index PIP and MP cases: the README's comparison.
# python3 -m venv /tmp/v && /tmp/v/bin/pip install numpy scipy && /tmp/v/bin/python crates/pure/exoglove-calib/benches/scipy_de.py
import math, time, sys
import numpy as np
from scipy.optimize import differential_evolution

def model_emax(h, l1, postures):
    h1, h2, h3, h4 = h
    r1, r2 = math.hypot(h1, h2), math.hypot(h3, h4)
    phi = math.atan2(h1, h2) + math.atan2(h3, h4)
    e = 0.0
    for t, a in postures:
        ac2 = (2 * l1 * math.sin(math.radians(a) / 2)) ** 2
        g = (r1 * r1 + r2 * r2 - ac2) / (2 * r1 * r2)
        if abs(g) > 1:
            return 1e3
        th = math.acos(g) + phi - math.pi
        e = max(e, abs(math.degrees(th) - t))
    return e

def violation(h, l1, rel):
    h1, h2, h3, h4 = h
    v = 0.0
    for a, b in rel:
        v += max(0.0, h[a] - h[b])
    ac90 = math.hypot(h1 + h4, h2 + h3)
    v += max(0.0, h2 + h4 - 2 * l1)
    v += max(0.0, ac90 - 2 * l1)
    v += max(0.0, ac90 - (math.hypot(h1, h2) + math.hypot(h3, h4)) + 1e-9)
    v += max(0.0, min(h2 - h1, h4 - h3))
    return v

cases = {
    "index.pip": (30.0, [(0, 34.43), (30, 58.34), (60, 81.04), (90, 100.01)],
                  [(20, 30), (5, 12), (20, 30), (7, 15)], [(0, 2), (1, 3)]),
    "index.mp": (35.0, [(0, 60.08), (30, 85.41), (60, 109.3), (90, 128.4)],
                 [(24.99, 26), (20, 25), (25, 30), (10, 16)], [(0, 2), (3, 1)]),
}
if __name__ == "__main__":
    for name, (l1, post, bounds, rel) in cases.items():
        f = lambda h: model_emax(h, l1, post) + 1e3 * violation(h, l1, rel)
        t0 = time.perf_counter()
        r = differential_evolution(f, bounds, tol=1e-10, polish=True, seed=1, maxiter=5000)
        dt = time.perf_counter() - t0
        print(f"{name}: E_max {model_emax(r.x, l1, post):.4f} deg, violation {violation(r.x, l1, rel):.2e}, "
              f"{r.nfev} evaluations, {dt:.2f} s, h = {np.round(r.x, 4)}")
