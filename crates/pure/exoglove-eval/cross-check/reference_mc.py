# An independent cross-check (numpy + scipy) of the reference Monte Carlo
# figures (`exoglove_eval::reference::TABLE`): the same protocol in code that
# shares nothing with `exoglove evaluate`, to check it against, and to show
# which unstated choices the reference two-posture column depends on.
#
#   python3 -m venv /tmp/v && /tmp/v/bin/pip install numpy scipy
#   /tmp/v/bin/python crates/pure/exoglove-eval/cross-check/reference_mc.py [trials] [seed]
#
# Setting (the reference): Table 1 index PIP truth, l1 = 30 mm; the finger sits at
# block + N(0, s) deg; alpha sensor noise N(0, 0.1 deg), 10 samples averaged;
# ruler values = truth + N(0, 1 mm); least squares on the theta error, started
# at the ruler values; score = theta error of the calibrated model over
# 0..90 deg every 0.5 deg; median over the trials of the per-trial RMS / max.
#
# Two-posture variants (blocks 0 and 90 deg, h1 and h3 fixed at the ruler):
#   lsq      least squares in (h2, h4) from the ruler values (scipy TRF)
#   roots    the closed form (Eq 11 at 0 and 90 deg), the root nearest the
#            ruler values; the parabola's vertex when there is no real root
#            (what `exoglove evaluate`'s two-posture does)
#   dropped  the closed form, and sessions with no real root left out of the
#            median (a survivor statistic: about half the sessions)
#   prior    all four h, least squares with the ruler as a prior on h1, h3
import sys
import numpy as np
from scipy.optimize import least_squares

L1 = 30.0
TRUTH = np.array([22.4364, 7.0564, 24.9915, 10.5156])
GRID = np.radians(np.arange(0.0, 90.0001, 0.5))
REFERENCE = {0.25: "0.29 0.15 0.12 0.37", 0.5: "0.51 0.29 0.22 0.48", 1.0: "1.03 0.56 0.48 0.81"}


def ident(h):
    h1, h2, h3, h4 = h
    return np.hypot(h1, h2), np.hypot(h3, h4), np.arctan2(h1, h2) + np.arctan2(h3, h4)


def theta(h, a):
    r1, r2, phi = ident(h)
    g = np.clip((r1 * r1 + r2 * r2 - (2 * L1 * np.sin(a / 2)) ** 2) / (2 * r1 * r2), -1, 1)
    return np.arccos(g) + phi - np.pi


def alpha(h, t):
    r1, r2, phi = ident(h)
    ac2 = r1 * r1 + r2 * r2 + 2 * r1 * r2 * np.cos(t - phi)
    return 2 * np.arcsin(np.sqrt(ac2) / (2 * L1))


A_GRID = alpha(TRUTH, GRID)


def score(h):
    e = np.degrees(theta(h, A_GRID) - GRID)
    return np.sqrt(np.mean(e * e)), np.abs(e).max()


def session(rng, s_deg, blocks_deg):
    b = np.radians(np.asarray(blocks_deg, float))
    actual = b + np.radians(s_deg) * rng.standard_normal(len(b))
    a = alpha(TRUTH, actual)[:, None] + np.radians(0.1) * rng.standard_normal((len(b), 10))
    return b, a.mean(axis=1)


def two_closed_form(ruler, b, a):
    """h for the roots variant, and whether a real root existed."""
    d = (2 * L1 * np.sin(a / 2)) ** 2
    h1, h3 = ruler[0], ruler[2]
    s = np.sqrt(max(d[0] - (h1 - h3) ** 2, 1e-12))  # h2 + h4
    qa, qb, qc = 2.0, 2 * (h1 - s - h3), h1 * h1 + (s + h3) ** 2 - d[1]
    disc = qb * qb - 4 * qa * qc
    if disc < 0:
        h4 = -qb / (2 * qa)  # the vertex: the least-squares answer
        return [h1, s - h4, h3, h4], False
    roots = [(-qb + r) / (2 * qa) for r in (np.sqrt(disc), -np.sqrt(disc))]
    cands = [[h1, s - r, h3, r] for r in roots if s - r >= 0 and r >= 0] or [[h1, s - roots[0], h3, roots[0]]]
    cands.sort(key=lambda h: np.hypot(h[1] - ruler[1], h[3] - ruler[3]))
    return cands[0], True


def run(s_deg, trials, seed):
    rng = np.random.default_rng(seed)
    out = {k: [] for k in ["3", "4", "7", "2 lsq", "2 roots", "2 dropped", "2 prior"]}
    for _ in range(trials):
        ruler = TRUTH + 1.0 * rng.standard_normal(4)
        for k, blocks in [("3", (0, 30, 60)), ("4", (0, 30, 60, 90)), ("7", (0, 15, 30, 45, 60, 75, 90))]:
            b, a = session(rng, s_deg, blocks)
            out[k].append(score(least_squares(lambda h: theta(h, a) - b, ruler).x))
        b, a = session(rng, s_deg, (0, 90))
        x = least_squares(lambda x: theta([ruler[0], x[0], ruler[2], x[1]], a) - b, [ruler[1], ruler[3]]).x
        out["2 lsq"].append(score([ruler[0], x[0], ruler[2], x[1]]))
        h, real = two_closed_form(ruler, b, a)
        out["2 roots"].append(score(h))
        if real:
            out["2 dropped"].append(score(h))
        sig = np.radians(np.hypot(s_deg, 0.1 / np.sqrt(10)))
        prior = least_squares(
            lambda h: np.concatenate([(theta(h, a) - b) / sig, [h[0] - ruler[0], h[2] - ruler[2]]]), ruler
        ).x
        out["2 prior"].append(score(prior))
    return {k: (np.median([v[0] for v in vs]), np.median([v[1] for v in vs]), len(vs)) for k, vs in out.items()}


def main():
    trials = int(sys.argv[1]) if len(sys.argv) > 1 else 300
    seed = int(sys.argv[2]) if len(sys.argv) > 2 else 0
    print(f"seed {seed}, {trials} trials; median RMS / max, deg (n = trials kept)")
    for s in (0.25, 0.5, 1.0):
        r = run(s, trials, seed)
        cells = "  ".join(f"{k} {v[0]:.3f}/{v[1]:.3f}" + (f" (n {v[2]})" if v[2] != trials else "") for k, v in r.items())
        print(f"s {s}: {cells}\n        reference (3 4 7 2): {REFERENCE[s]}")


if __name__ == "__main__":
    main()
