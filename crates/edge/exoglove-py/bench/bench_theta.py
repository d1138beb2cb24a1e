"""Benchmark: theta for 1e6 link angles from a numpy array (no Python loop).

    scripts/test-python --bench      # builds the wheel in release, then runs this

Prints the best of several runs in million angles per second of wall-clock
time (all cores: long arrays are split across threads), and in million
angles per CPU-second (``time.process_time``, the work itself, which a
machine loaded by other processes does not change much; run it with
``RAYON_NUM_THREADS=1`` for one core's figure).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from exoglove import JointModel


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--n", type=int, default=1_000_000, help="angles per call")
    p.add_argument("--repeat", type=int, default=20, help="calls timed (the best is reported)")
    a = p.parse_args()
    # Table 1 of the paper, index PIP joint.
    m = JointModel(30.0, [22.4364, 7.0564, 24.9915, 10.5156], name="index.pip")
    lo, hi = m.alpha_range_deg
    alphas = np.linspace(lo + 1e-6, hi - 1e-6, a.n)
    m.theta_deg(alphas)  # warm-up
    best = best_cpu = float("inf")
    for _ in range(a.repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        theta = m.theta_deg(alphas)
        best = min(best, time.perf_counter() - t0)
        best_cpu = min(best_cpu, time.process_time() - c0)
    assert theta.shape == alphas.shape and np.isfinite(theta).all()
    print(f"theta_deg: {a.n} angles in {best * 1e3:.2f} ms (best of {a.repeat}): {a.n / best / 1e6:.1f} M angles/s; "
          f"{best_cpu * 1e3:.2f} ms of CPU: {a.n / best_cpu / 1e6:.1f} M angles per CPU-second")


if __name__ == "__main__":
    main()
