"""calibrate() reproduces the paper's optimum with its certificate, from a
TOML path or a dict, through the CLI's parser and with its messages."""

from __future__ import annotations

import json
import subprocess
import tomllib

import numpy as np
import pytest

from exoglove import calibrate


def test_the_papers_pip_optimum_with_its_certificate(examples):
    cal = calibrate(examples / "index_pip.toml")
    pip = cal["index.pip"]
    assert round(pip.e_max_deg, 4) == 0.1192
    cert = pip.certificate
    assert cert is not None and cert.proven and cert.kind == "lp"
    assert cert.lower_bound_deg <= pip.e_max_deg <= cert.lower_bound_deg + cert.gap_deg + 1e-12
    assert cert.lower_bound_deg > 0.1191
    np.testing.assert_allclose(np.abs(pip.residuals_deg), pip.e_max_deg, atol=1e-6)
    r1, r2, phi = pip.identifiable
    assert (round(r1, 4), round(r2, 4), round(phi, 4)) == (23.7660, 26.8858, 139.6600)
    # h4 is not determined by the postures: a range, not a number.
    lo, hi = pip.h_range_mm[3]
    assert lo <= pip.h_mm[3] <= hi and hi - lo > 3.0


def test_the_papers_mp_optimum_is_proven_by_branch_and_bound(examples):
    mp = calibrate(examples / "index_mp.toml")["index.mp"]
    assert round(mp.e_max_deg, 4) == 0.3443
    assert mp.certificate.kind == "branch-and-bound" and mp.certificate.proven
    assert mp.certificate.lower_bound_deg > 0.3443 - 1e-4
    assert mp.constraints_satisfied


def test_equals_the_cli_json_and_gives_phalanx_lengths(exoglove, examples):
    path = examples / "index_finger.toml"
    cli = json.loads(subprocess.run([str(exoglove), "calibrate", str(path), "--json"],
                                    capture_output=True, text=True, check=True, timeout=120).stdout)
    cal = calibrate(path)
    assert [j.name for j in cal.joints] == [j["name"] for j in cli["joints"]]
    for ours, theirs in zip(cal.joints, cli["joints"]):
        assert list(ours.h_mm) == theirs["h_mm"]
        assert ours.e_max_deg == theirs["e_max_deg"]
        assert ours.phalanx_mm == theirs["phalanx_mm"]
        assert list(ours.phalanx_range_mm) == theirs["phalanx_range_mm"]
    assert cal.phalanx_mm("index") == cli["fingers"][0]["phalanx_mm"]
    assert set(cal.phalanx_mm("index")) == {"mp", "pip", "dip"}
    # The calibrated h as a model.
    m = cal["index.pip"].model()
    assert abs(m.theta_deg(58.34) - 30.0) <= cal["index.pip"].e_max_deg + 1e-9


def test_a_dict_of_the_files_schema_gives_the_same_result(examples):
    with open(examples / "index_pip.toml", "rb") as f:
        as_dict = tomllib.load(f)
    a = calibrate(as_dict)["index.pip"]
    b = calibrate(examples / "index_pip.toml")["index.pip"]
    assert a.h_mm == b.h_mm and a.e_max_deg == b.e_max_deg


def test_methods_and_objectives(examples):
    ga = calibrate(examples / "index_pip.toml", method="ga", seed=7, generations=60)["index.pip"]
    assert ga.certificate is None and ga.ga["seed"] == 7 and ga.e_max_deg >= 0.1191
    lsq = calibrate(examples / "index_pip.toml", objective="lsq")["index.pip"]
    assert lsq.objective == "lsq" and lsq.e_rms_deg <= ga.e_rms_deg + 1e-9
    with pytest.raises(ValueError, match='method = "newton" is not one of'):
        calibrate(examples / "index_pip.toml", method="newton")
    with pytest.raises(ValueError, match='objective = "l1" is not one of'):
        calibrate(examples / "index_pip.toml", objective="l1")


def test_bad_files_are_value_errors_with_the_clis_message(exoglove, examples, tmp_path):
    text = (examples / "index_pip.toml").read_text()
    bad = tmp_path / "bad.toml"
    bad.write_text(text.replace('name = "index.pip"', 'name = "Index.PIP"'))
    p = subprocess.run([str(exoglove), "calibrate", str(bad)], capture_output=True, text=True, timeout=60)
    assert p.returncode != 0
    with pytest.raises(ValueError) as e:
        calibrate(bad)
    assert str(e.value) == p.stderr.strip().removeprefix("error: ")
    with pytest.raises(ValueError, match="unknown field `foo`"):
        calibrate({"joint": [{"name": "index.pip", "foo": 1}]})
    with pytest.raises(OSError):
        calibrate(tmp_path / "missing.toml")
