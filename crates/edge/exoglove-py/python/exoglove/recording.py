"""Recordings of ``exoglove run --record FILE``: the CSV and its hello sidecar."""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from typing import Any, Dict, Optional, Tuple, Union

import pandas as pd

from . import _native


@dataclass(frozen=True)
class Recording:
    """A recording: its rows, its ``hello`` and what was skipped."""

    data: "pd.DataFrame"
    hello: Optional[Dict[str, Any]]
    skipped_partial_bytes: int

    def __iter__(self):
        # ``df, hello = read_recording(path)``
        return iter((self.data, self.hello))


def read_recording(path: Union[str, "os.PathLike[str]"]) -> Recording:
    """Reads a CSV recording of ``exoglove run --record FILE``.

    Returns a :class:`Recording` that unpacks as ``(data, hello)``: ``data``
    is a pandas DataFrame with the CSV's columns, units in the names
    (``seq``, ``device_time_us``, ``capture_ns``, ``publish_ns``, ``session``
    (0 in files from before that column; one more per reconnect), then per
    joint ``<joint>.theta_rad``, ``<joint>.alpha_rad``, ``<joint>.ok``, then
    ``force<i>_n``); ``hello`` is the sidecar ``FILE.hello.json`` (the
    calibration, device and phalanx lengths) as a dict, or ``None``.

    The reader is the one ``exoglove replay`` uses: only whole rows are read
    (a trailing partial line of a killed run is skipped and counted in
    ``skipped_partial_bytes``), and a sidecar that does not match the columns
    is an error. Raises :class:`ValueError` with replay's message.
    """
    columns, hello_json, skipped = _native.read_recording_columns(os.fspath(path))
    data = pd.DataFrame({name: values for name, values in columns})
    # As the stream sends it (and the sidecar stores it): tagged "type": "hello".
    hello = None if hello_json is None else {"type": "hello", **json.loads(hello_json)}
    return Recording(data=data, hello=hello, skipped_partial_bytes=skipped)
