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


def test_the_clock_map_keeps_device_spacing_and_slews_down():
    from exoglove.lsl import SLEW_FRACTION, DeviceClockMap

    # Latency 5 ms with jitter in the first second: the offset is its minimum.
    first = [(100.0 + i * 1e-3 + 0.005 + (0.002 if i % 7 else 0.0), 1_000_000 + 1000 * i) for i in range(1000)]
    m = DeviceClockMap(first)
    assert m.offset == pytest.approx(100.0 + 0.005 - 1.0, abs=1e-12)
    stamps = [m.stamp(a, d) for a, d in first]
    assert np.allclose(np.diff(stamps), 1e-3, rtol=0, atol=1e-12)  # exactly the device's spacing
    # Late arrivals (a stalled machine) change nothing.
    t = [m.stamp(101.5 + 0.2, 1_000_000 + 1000 * 1000), m.stamp(101.7, 1_000_000 + 1000 * 1001)]
    assert t[1] - t[0] == pytest.approx(1e-3, abs=1e-12)
    # A latency 3 ms lower: slewed to, by at most 10 % of each step, then exact again.
    before = m.offset
    d0 = 1_000_000 + 1000 * 1002
    out = [m.stamp(99.002 + (d0 + 1000 * i) * 1e-6, d0 + 1000 * i) for i in range(100)]
    steps = np.diff(out)
    assert (steps >= (1 - SLEW_FRACTION) * 1e-3 - 1e-12).all() and (steps <= 1e-3 + 1e-12).all()
    assert m.offset == pytest.approx(before - 0.003, abs=1e-12)
    assert np.allclose(steps[-50:], 1e-3, rtol=0, atol=1e-12)
    # The device clock restarts: estimated anew.
    assert m.stamp(200.0, 500) == pytest.approx(200.0, abs=1e-12)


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
        # Timestamps are the device clock: whole periods of 1 ms apart (one,
        # unless the glove or the WebSocket lost samples on a loaded
        # machine), exactly while the clock offset holds, within 10 % while
        # it slews to a lower latency; never backwards.
        steps = np.diff(np.array(stamps))
        k = np.round(steps / 0.001)
        assert (k >= 1).all() and (steps > 0).all(), steps[k < 1][:10]
        assert (np.abs(steps - k * 0.001) <= 0.1 * k * 0.001 + 1e-9).all()
        # (That they are exact while the offset holds: test_the_clock_map_*.)
    finally:
        if bridge is not None and bridge.poll() is None:
            bridge.terminate()
            bridge.wait(timeout=10)
        log.close()
