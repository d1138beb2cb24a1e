"""Type stubs of the native core ``exoglove._native`` (Rust, PyO3)."""

from typing import Any, Dict, List, Optional, Sequence, Tuple, Union, overload

import numpy as np
import numpy.typing as npt

__version__: str

_Angles = Union[npt.ArrayLike, np.ndarray]

class JointModel:
    """The four-bar measurement model of one finger joint (Eqs 1-6 of the paper).

    ``JointModel(l1_mm, h_mm)`` with the link length and h1..h4 in mm. With
    ``require_constraints`` (the default, as ``exoglove model``) a geometry
    violating Eqs 7-10 is a ``ValueError``; ``constraints()`` reports them.

    The functions take a number (and return a float) or anything numpy turns
    into a float array (and return an array of its shape). Angles are in
    degrees. Invalid input (NaN, an angle outside the linkage's reach) raises
    ``ValueError`` with the CLI's message; for arrays it names the first bad
    element as ``joint[i]``.
    """

    def __init__(
        self,
        l1_mm: float,
        h_mm: Sequence[float],
        name: str = "joint",
        require_constraints: bool = True,
    ) -> None: ...
    @property
    def name(self) -> str: ...
    @property
    def l1_mm(self) -> float: ...
    @property
    def h_mm(self) -> Tuple[float, float, float, float]: ...
    @property
    def r1_mm(self) -> float: ...
    @property
    def r2_mm(self) -> float: ...
    @property
    def phi_deg(self) -> float: ...
    @property
    def alpha_range_deg(self) -> Tuple[float, float]: ...
    @property
    def theta_range_deg(self) -> Tuple[float, float]: ...
    @overload
    def theta_deg(self, alpha_deg: float) -> float: ...
    @overload
    def theta_deg(self, alpha_deg: _Angles) -> np.ndarray: ...
    @overload
    def alpha_deg(self, theta_deg: float) -> float: ...
    @overload
    def alpha_deg(self, theta_deg: _Angles) -> np.ndarray: ...
    @overload
    def k(self, theta_deg: float) -> float: ...
    @overload
    def k(self, theta_deg: _Angles) -> np.ndarray: ...
    @overload
    def torque_per_newton_nmm(self, theta_deg: float) -> float: ...
    @overload
    def torque_per_newton_nmm(self, theta_deg: _Angles) -> np.ndarray: ...
    def constraints(self) -> Dict[str, Dict[str, Any]]:
        """Eqs 7-10: ``{"eq7": {"formula", "margin_mm", "holds"}, ...}``."""
        ...

def calibrate_toml(
    text: str,
    source: str,
    method: str = "optimal",
    objective: str = "minimax",
    seed: int = ...,
    generations: int = ...,
    population: int = ...,
    max_spread_deg: float = 1.0,
    gap_tol_deg: float = ...,
    max_boxes: int = ...,
    placement_sd_deg: float = ...,
    sensor_sd_deg: float = ...,
    ruler_sd_mm: float = ...,
) -> str:
    """``exoglove calibrate --json`` on a calibration file's text; returns the JSON."""
    ...

def dict_json_to_toml(json_text: str) -> str:
    """The TOML text of a calibration file given as a dict's JSON."""
    ...

def read_recording_columns(
    path: str,
) -> Tuple[List[Tuple[str, np.ndarray]], Optional[str], int]:
    """``(columns, hello_json, skipped_partial_bytes)`` of a CSV recording."""
    ...
