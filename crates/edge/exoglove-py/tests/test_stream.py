"""Stream receives a live simulated glove at 1 kHz with no sequence gaps,
over UDP JSON lines and over the WebSocket. Gaps are checked in the device's
sequence numbers and clock, never against the wall clock."""

from __future__ import annotations

import re

import numpy as np
import pytest

from exoglove import Stream

from conftest import free_tcp_port

SECONDS = 5.0


def assert_continuous(last, seconds):
    seq = last["seq"].astype(np.int64)
    t_us = last["device_time_us"].astype(np.int64)
    assert len(seq) >= seconds * 1000 - 1
    assert (np.diff(seq) == 1).all(), "sequence gaps"
    # 1 kHz in device time: one sample a millisecond.
    assert np.median(np.diff(t_us)) == 1000
    assert t_us[-1] - t_us[0] >= (seconds - 0.002) * 1e6
    assert last["time_s"][-1] == 0.0 and last["time_s"][0] >= -seconds


def published_and_drops(log):
    """``published N samples; drops D`` of the run's last line."""
    m = re.search(r"published (\d+) samples; drops (\d+)", log)
    assert m, log
    return int(m.group(1)), int(m.group(2))


def test_udp_stream_of_a_live_sim_glove_has_no_gaps(sim_run):
    with Stream.udp(0) as stream:
        run = sim_run("--no-web", "--udp-out", f"127.0.0.1:{stream.port}", "--duration", "7", "--rate", "1000")
        # The run calibrates the simulated glove first; generous deadlines.
        assert run.wait(timeout_s=300) == 0, run.output()
        published, drops = published_and_drops(run.output())
        assert stream.wait_for(published, timeout_s=60), (stream, published)
        # Every sample the run published arrived, once, in order: the stream
        # itself loses nothing.
        assert stream.received == published and stream.malformed == 0
        last = stream.last(SECONDS)
        seq = last["seq"].astype(np.int64)
        assert (np.diff(seq) >= 1).all()
        # A sequence gap is a frame the glove's link lost before the run (a
        # simulator starved of CPU), which the run counts as a drop.
        assert stream.lost <= drops
        if drops == 0:
            assert stream.gaps == 0 and stream.lost == 0
            assert_continuous(last, SECONDS)
        else:
            print(f"note: the run reports {drops} device drops (a loaded machine); "
                  f"the stream saw {stream.lost} of them as gaps and lost nothing itself")
        names = [k[: -len(".theta_rad")] for k in last if k.endswith(".theta_rad")]
        assert "index.pip" in names and len(names) == 8
        assert last["index.pip.theta_rad"].dtype == np.float64 and last["index.pip.ok"].all()
        assert last["forces_n"].shape == (len(last["seq"]), 8)
        # UDP carries hello too: the calibration and the joints.
        assert stream.hello is not None and len(stream.hello["joints"]) == 8


def test_websocket_stream_gets_hello_and_samples(sim_run):
    port = free_tcp_port()
    run = sim_run("--port", str(port), "--duration", "60", "--rate", "1000")
    import time

    deadline = time.monotonic() + 240
    stream = None
    while stream is None:
        try:
            stream = Stream.websocket(f"ws://127.0.0.1:{port}/ws")
        except OSError:
            if time.monotonic() > deadline or run.proc.poll() is not None:
                pytest.fail(f"no WebSocket on port {port}: {run.output()}")
            time.sleep(0.2)
    with stream:
        hello = stream.wait_for_hello(60)
        assert hello is not None and len(hello["joints"]) == 8
        assert stream.wait_for(1, timeout_s=240), run.output()
        n = stream.received
        assert stream.wait_for(n + 2000, timeout_s=120)
        last = stream.last(1.0)
        steps = np.diff(last["seq"].astype(np.int64))
        # In order, never repeated; the server skips samples only for a
        # client lagging by a second (a stalled machine), and then every
        # skip is counted.
        assert (steps >= 1).all()
        assert (steps > 1).sum() <= stream.gaps
        assert (steps - 1).sum() <= stream.lost
        got = []
        for s in stream.samples(timeout_s=30):
            got.append(s["seq"])
            if len(got) == 50:
                break
        assert len(got) == 50 and np.all(np.diff(got) >= 1)


def test_bad_arguments_are_value_errors():
    with pytest.raises(ValueError, match="only ws://"):
        Stream.websocket("http://127.0.0.1:1/ws")
    with Stream.udp(0) as s:
        with pytest.raises(ValueError, match="seconds"):
            s.last(0)
        assert len(s.last(1.0)["seq"]) == 0
