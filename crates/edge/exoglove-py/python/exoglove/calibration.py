"""Calibration of h1..h4 from block postures: ``exoglove calibrate`` as a function."""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from typing import Any, Dict, List, Mapping, Optional, Tuple, Union

import numpy as np

from . import _native


@dataclass(frozen=True)
class Certificate:
    """Proof of optimality of a calibration (method ``optimal``).

    ``lower_bound_deg``: no h inside the bounds, relations and Eqs 7-10 fits
    better (E_max, or E_rms with objective ``lsq``); ``gap_deg``: how far the
    returned fit may be above that bound; ``proven``: the search closed (the
    gap is within tolerance), rather than running out of its box budget.
    """

    kind: str
    lower_bound_deg: float
    gap_deg: float
    proven: bool
    boxes: int


@dataclass(frozen=True)
class JointCalibration:
    """The calibration of one joint (the keys of ``exoglove calibrate --json``)."""

    name: str
    method: str
    objective: str
    l1_mm: float
    h_mm: Tuple[float, float, float, float]
    r1_mm: float
    r2_mm: float
    phi_deg: float
    e_max_deg: float
    e_rms_deg: float
    residuals_deg: np.ndarray
    h_range_mm: Tuple[Tuple[float, float], ...]
    constraints_satisfied: bool
    constraint_margins_mm: Dict[str, float]
    postures: List[Dict[str, Any]]
    certificate: Optional[Certificate]
    ga: Optional[Dict[str, int]]
    phalanx_mm: Optional[float]
    phalanx_range_mm: Optional[Tuple[float, float]]

    @property
    def identifiable(self) -> Tuple[float, float, float]:
        """``(r1_mm, r2_mm, phi_deg)``: what the postures determine."""
        return (self.r1_mm, self.r2_mm, self.phi_deg)

    def model(self) -> "_native.JointModel":
        """The :class:`~exoglove.JointModel` of the calibrated h."""
        return _native.JointModel(self.l1_mm, list(self.h_mm), name=self.name)


@dataclass(frozen=True)
class Calibration:
    """Every joint of a calibration file, calibrated, and the phalanx lengths
    of its complete fingers."""

    method: str
    objective: str
    seed: int
    joints: List[JointCalibration]
    fingers: Dict[str, Dict[str, Any]]
    warnings: List[Dict[str, Any]]

    def __getitem__(self, name: str) -> JointCalibration:
        for j in self.joints:
            if j.name == name:
                return j
        raise KeyError(f"no joint {name!r} (joints: {', '.join(j.name for j in self.joints)})")

    def phalanx_mm(self, finger: str) -> Dict[str, float]:
        """Phalanx lengths of ``finger`` by joint (``{"mp": ..., "pip": ..., "dip": ...}``), mm."""
        return dict(self.fingers[finger]["phalanx_mm"])


def _joint(d: Mapping[str, Any]) -> JointCalibration:
    cert = d.get("certificate")
    return JointCalibration(
        name=d["name"],
        method=d["method"],
        objective=d["objective"],
        l1_mm=d["l1_mm"],
        h_mm=tuple(d["h_mm"]),
        r1_mm=d["r1_mm"],
        r2_mm=d["r2_mm"],
        phi_deg=d["phi_deg"],
        e_max_deg=d["e_max_deg"],
        e_rms_deg=d["e_rms_deg"],
        residuals_deg=np.asarray(d["residuals_deg"], dtype=float),
        h_range_mm=tuple(tuple(r) for r in d["h_range_mm"]),
        constraints_satisfied=d["constraints_satisfied"],
        constraint_margins_mm=dict(d["constraint_margins_mm"]),
        postures=list(d["postures"]),
        certificate=None
        if cert is None
        else Certificate(
            kind=cert["kind"],
            lower_bound_deg=cert["lower_bound_deg"],
            gap_deg=cert["certified_gap_deg"],
            proven=cert["closed"],
            boxes=cert["boxes"],
        ),
        ga=d.get("ga"),
        phalanx_mm=d.get("phalanx_mm"),
        phalanx_range_mm=None if d.get("phalanx_range_mm") is None else tuple(d["phalanx_range_mm"]),
    )


def calibrate(
    source: Union[str, "os.PathLike[str]", Mapping[str, Any]],
    method: str = "optimal",
    objective: str = "minimax",
    **options: Any,
) -> Calibration:
    """Calibrates every joint of a calibration file.

    ``source`` is the path of a calibration file (TOML) or a dict of the same
    schema (``{"phalanx": {...}, "joint": [{"name": ..., "l1_mm": ...,
    "bounds_mm": ..., "posture": [...]}, ...]}``); both go through the
    parser of ``exoglove calibrate``. ``method``: ``optimal`` (certified
    global optimum), ``ga``, ``two-posture`` or ``map``; ``objective``:
    ``minimax`` (the paper's E_max) or ``lsq``. Keyword ``options`` are the
    CLI's: ``seed``, ``generations``, ``population``, ``max_spread_deg``,
    ``gap_tol_deg``, ``max_boxes``, ``placement_sd_deg``, ``sensor_sd_deg``,
    ``ruler_sd_mm``.

    Raises :class:`ValueError` with the CLI's message for invalid input and
    :class:`OSError` when the file cannot be read.
    """
    if isinstance(source, Mapping):
        text = _native.dict_json_to_toml(json.dumps(source, allow_nan=True))
        name = "<dict>"
    else:
        name = os.fspath(source)
        with open(name, encoding="utf-8") as f:
            text = f.read()
    out = json.loads(_native.calibrate_toml(text, name, method, objective, **options))
    return Calibration(
        method=out["method"],
        objective=out["objective"],
        seed=out["seed"],
        joints=[_joint(j) for j in out["joints"]],
        fingers={f["finger"]: {"phalanx_mm": f["phalanx_mm"], "phalanx_range_mm": f["phalanx_range_mm"]} for f in out["fingers"]},
        warnings=list(out.get("warnings", [])),
    )
