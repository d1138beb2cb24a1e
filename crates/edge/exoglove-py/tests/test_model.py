"""The vectorised model equals ``exoglove model`` at the paper's Table 1
points, and rejects invalid input with the CLI's messages."""

from __future__ import annotations

import json
import math
import subprocess

import numpy as np
import pytest

from exoglove import JointModel

# Table 1 of the paper: index finger PIP, MP, DIP (l1, h1..h4 in mm) and the
# link angles read at the block postures 0/30/60/90 deg (PIP and MP: the
# paper's; DIP: those of the DIP geometry at Eq 16's flexions).
TABLE1 = {
    "index.pip": (30.0, [22.4364, 7.0564, 24.9915, 10.5156], [34.43, 58.34, 81.04, 100.01]),
    "index.mp": (35.0, [24.9985, 22.4404, 28.6205, 11.9180], [60.08, 85.41, 109.3, 128.4]),
    "index.dip": (25.0, [20.0002, 7.1250, 22.2694, 7.1270], [33.55, 46.69, 61.87, 78.74]),
}


def cli(exoglove, l1, h, *args):
    p = subprocess.run(
        [str(exoglove), "model", "--l1-mm", repr(l1), "--h-mm", ",".join(map(repr, h)), *args],
        capture_output=True, text=True, timeout=60,
    )
    return p


@pytest.mark.parametrize("joint", sorted(TABLE1))
def test_theta_equals_the_cli_at_table1_points(exoglove, joint):
    l1, h, alphas = TABLE1[joint]
    m = JointModel(l1, h, name=joint)
    theta = m.theta_deg(np.array(alphas))
    assert theta.shape == (4,)
    for a, t in zip(alphas, theta):
        row = json.loads(cli(exoglove, l1, h, "--alpha-deg", repr(a), "--json").stdout)
        assert abs(t - row["theta_deg"]) <= 1e-9
        assert abs(m.k(row["theta_deg"]) - row["k"]) <= 1e-9 * max(1.0, abs(row["k"]))
        assert abs(m.torque_per_newton_nmm(row["theta_deg"]) - row["torque_per_newton_nmm"]) <= 1e-9
        # and back: alpha(theta(alpha)) = alpha
        assert abs(m.alpha_deg(float(t)) - a) <= 1e-9


@pytest.mark.parametrize("joint", sorted(TABLE1))
def test_the_table_equals_the_cli(exoglove, joint):
    l1, h, _ = TABLE1[joint]
    m = JointModel(l1, h, name=joint)
    table = json.loads(cli(exoglove, l1, h, "--table", "--step-deg", "15", "--json", "--name", joint).stdout)
    thetas = np.array([r["theta_deg"] for r in table["rows"]])
    np.testing.assert_allclose(m.alpha_deg(thetas), [r["alpha_deg"] for r in table["rows"]], rtol=0, atol=1e-9)
    np.testing.assert_allclose(m.k(thetas), [r["k"] for r in table["rows"]], rtol=1e-9, atol=0)
    np.testing.assert_allclose(m.torque_per_newton_nmm(thetas), [r["torque_per_newton_nmm"] for r in table["rows"]],
                               rtol=0, atol=1e-9)
    assert abs(m.r1_mm - table["r1_mm"]) <= 1e-12 and abs(m.phi_deg - table["phi_deg"]) <= 1e-9
    assert m.alpha_range_deg == pytest.approx((table["alpha_min_deg"], table["alpha_max_deg"]), abs=1e-9)


def test_shapes_and_scalars():
    l1, h, alphas = TABLE1["index.pip"]
    m = JointModel(l1, h)
    grid = np.array(alphas * 3).reshape(3, 4)
    assert m.theta_deg(grid).shape == (3, 4)
    assert isinstance(m.theta_deg(58.34), float)
    # Non-contiguous input and a list give the same values.
    np.testing.assert_array_equal(m.theta_deg(grid.T), m.theta_deg(grid).T)
    np.testing.assert_array_equal(m.theta_deg(alphas), m.theta_deg(np.array(alphas)))


def test_nan_and_unreachable_alpha_are_value_errors_with_the_cli_message(exoglove):
    l1, h, _ = TABLE1["index.pip"]
    m = JointModel(l1, h, name="index.pip")
    for bad in ["5", "nan", "170"]:
        p = cli(exoglove, l1, h, "--alpha-deg", bad, "--name", "index.pip")
        assert p.returncode != 0
        expected = p.stderr.strip().removeprefix("error: ")
        with pytest.raises(ValueError) as e:
            m.theta_deg(float(bad))
        assert str(e.value) == expected
    with pytest.raises(ValueError, match=r"^index\.pip\[2\]: alpha is not a finite number \(NaN\)$"):
        m.theta_deg(np.array([34.43, 58.34, math.nan, 81.04]))
    with pytest.raises(ValueError, match=r"^index\.pip\[1\]: alpha = 5\.0000 deg is outside the reachable range"):
        m.theta_deg([34.43, 5.0])
    with pytest.raises(ValueError, match="theta"):
        m.alpha_deg(np.array([0.0, 400.0]))


def test_invalid_geometry_is_the_clis_error(exoglove):
    p = cli(exoglove, 30.0, [22.4364, -1.0, 24.9915, 10.5156], "--alpha-deg", "50")
    with pytest.raises(ValueError) as e:
        JointModel(30.0, [22.4364, -1.0, 24.9915, 10.5156])
    assert str(e.value) == p.stderr.strip().removeprefix("error: ")
    with pytest.raises(ValueError, match="exactly four"):
        JointModel(30.0, [1.0, 2.0])


def test_constraints_report_eqs_7_to_10():
    l1, h, _ = TABLE1["index.pip"]
    c = JointModel(l1, h).constraints()
    assert set(c) == {"eq7", "eq8", "eq9", "eq10"}
    assert all(v["holds"] for v in c.values())
    assert c["eq7"]["margin_mm"] == pytest.approx(2 * 30.0 - (7.0564 + 10.5156), abs=1e-12)
    # h1 <= h2 and h3 <= h4 violates Eq 10: refused unless asked for.
    with pytest.raises(ValueError, match="Eq 10"):
        JointModel(30.0, [5.0, 10.0, 5.0, 10.0])
    bad = JointModel(30.0, [5.0, 10.0, 5.0, 10.0], require_constraints=False).constraints()
    assert not bad["eq10"]["holds"] and bad["eq10"]["margin_mm"] < 0
