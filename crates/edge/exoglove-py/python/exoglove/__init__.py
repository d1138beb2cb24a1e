"""exoglove for Python: the exoskeleton force-feedback data glove's
measurement model, calibration engine, recordings and live stream.

The glove is the one of Sun, Bao et al., "Angle measurement and calibration
of force feedback dataglove": each finger joint carries a planar four-bar
linkage whose link angle alpha a sensor reads; the joint flexion theta
follows from alpha once h1..h4 are calibrated.

- :class:`JointModel`: theta(alpha), alpha(theta), k, torque per newton,
  vectorised over numpy arrays, and the design constraints (Eqs 7-10);
- :func:`calibrate`: the calibration engine on a calibration file (TOML path
  or dict), with its optimality certificate;
- :func:`read_recording`: a ``exoglove run --record`` CSV as a pandas
  DataFrame and its ``hello`` sidecar as a dict;
- :class:`Stream`: samples of a running ``exoglove run`` over UDP JSON lines
  (``--udp-out``) or its WebSocket, and the last N seconds as numpy arrays;
- ``python -m exoglove.lsl``: the live stream as a Lab Streaming Layer outlet.

Invalid input raises :class:`ValueError` with the message the CLI prints.
"""

from ._native import JointModel, __version__
from .calibration import Calibration, Certificate, JointCalibration, calibrate
from .recording import Recording, read_recording
from .stream import Stream

__all__ = [
    "JointModel",
    "Calibration",
    "Certificate",
    "JointCalibration",
    "calibrate",
    "Recording",
    "read_recording",
    "Stream",
    "__version__",
]
