"""An LSL inlet (pylsl) on loopback receives the bridge's samples with the
right labels, units and nominal rate, timestamps from the device clock, and
the calibration marker. Skipped, saying why, where liblsl cannot run."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
import uuid
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from conftest import free_tcp_port

try:
    import pylsl

    pylsl.local_clock()
    LSL_ERROR = None
except Exception as e:  # ImportError, or liblsl failing to load
    LSL_ERROR = f"pylsl/liblsl cannot run here: {e}"

pytestmark = pytest.mark.skipif(LSL_ERROR is not None, reason=LSL_ERROR or "")


def test_channel_labels_and_rate_helpers():
    from exoglove.lsl import channel_labels, nominal_rate_hz

    assert channel_labels(["index.pip", "thumb.dip"]) == ["index.pip.theta_rad", "thumb.dip.theta_rad"]
    assert nominal_rate_hz([0, 1000, 2000, 3000, 5000, 6000]) == 1000.0
    assert nominal_rate_hz([10, 2010, 4010]) == 500.0
    with pytest.raises(ValueError, match="did not advance"):
        nominal_rate_hz([5, 5, 5])


def resolve(prop, value, timeout_s=60.0):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        found = pylsl.resolve_byprop(prop, value, timeout=2.0)
        if found:
            return found[0]
    pytest.fail(f"no LSL stream with {prop} = {value!r}")


def test_an_lsl_inlet_receives_the_live_sim_glove(sim_run, tmp_path):
    port = free_tcp_port()
    run = sim_run("--port", str(port), "--duration", "120", "--rate", "1000")
    name = f"exoglove-test-{uuid.uuid4().hex[:8]}"
    log = open(tmp_path / "bridge.log", "w")
    # The bridge waits for the dashboard's WebSocket (the run calibrates first).
    deadline = time.monotonic() + 240
    bridge = None
    try:
        while bridge is None or bridge.poll() is not None:
            if time.monotonic() > deadline or run.proc.poll() is not None:
                pytest.fail(f"bridge did not start: {(tmp_path / 'bridge.log').read_text()} {run.output()}")
            if bridge is not None:
                time.sleep(0.5)
            bridge = subprocess.Popen(
                [sys.executable, "-m", "exoglove.lsl", "--ws", f"ws://127.0.0.1:{port}/ws", "--name", name,
                 "--duration-s", "60"], stdout=log, stderr=subprocess.STDOUT)
            time.sleep(1.0)

        info = resolve("name", name)
        assert info.type() == "Mocap" and info.channel_count() == 8
        assert info.nominal_srate() == 1000.0
        assert info.channel_format() == pylsl.cf_double64
        inlet = pylsl.StreamInlet(info)
        full = inlet.info(timeout=30.0)
        root = ET.fromstring(full.as_xml())
        chans = root.findall("./desc/channels/channel")
        labels = [c.findtext("label") for c in chans]
        assert "index.pip.theta_rad" in labels and len(labels) == 8
        assert all(l.endswith(".theta_rad") for l in labels)
        assert {c.findtext("unit") for c in chans} == {"radians"}
        assert root.findtext("./desc/acquisition/device_id")

        markers = pylsl.StreamInlet(resolve("name", f"{name}-markers"))
        markers.open_stream(timeout=30.0)
        inlet.open_stream(timeout=30.0)
        marker, _ = markers.pull_sample(timeout=60.0)
        assert marker is not None, "no calibration marker"
        event = json.loads(marker[0])
        assert event["event"] == "calibration"
        assert sorted(j["name"] for j in event["joints"]) == sorted(l[: -len(".theta_rad")] for l in labels)

        stamps, values = [], []
        deadline = time.monotonic() + 120
        while len(stamps) < 3000 and time.monotonic() < deadline:
            chunk, ts = inlet.pull_chunk(timeout=1.0, max_samples=1024)
            values += chunk
            stamps += ts
        assert len(stamps) >= 3000, f"only {len(stamps)} samples"
        v = np.array(values)
        assert v.shape[1] == 8 and np.isfinite(v).all()
        assert (np.abs(v) < 3.2).all()  # radians, not degrees
        # Timestamps are the device clock: 1 ms apart, consecutive (no gaps);
        # the mapping's offset may step down rarely (a lower latency seen).
        steps = np.diff(np.array(stamps))
        on_grid = np.abs(steps - 0.001) < 1e-6
        assert on_grid.mean() > 0.99, steps[~on_grid][:10]
        assert (steps > 0).all()
    finally:
        if bridge is not None and bridge.poll() is None:
            bridge.terminate()
            bridge.wait(timeout=10)
        log.close()
