"""The MuJoCo example client (examples/clients/python/exoglove_mujoco.py)
against a live simulated glove with force feedback: it poses its finger from
the stream, with the phalanx lengths of the stream's hello, and sends the
contact torques MuJoCo computes as haptics commands, which the glove accepts.

Skipped, saying why, where the mujoco package is not installed (the test
command installs it where PyPI has a wheel for this machine)."""

from __future__ import annotations

import json
import math
import os
import re
import socket
import subprocess
import sys
import time

import pytest

from conftest import REPO

CLIENT = REPO / "examples" / "clients" / "python" / "exoglove_mujoco.py"


def haptics_line(run, timeout_s):
    """The run's ``haptics:`` line: (address, token)."""
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        m = re.search(r"^haptics: .*JSON lines on udp (\S+?)[,;].* token ([0-9a-f]+)\s*$", run.output(), re.M)
        if m:
            return m.group(1), m.group(2)
        assert run.proc.poll() is None, run.output()
        time.sleep(0.1)
    pytest.fail(f"no haptics line within {timeout_s} s:\n{run.output()}")


def need_mujoco():
    """The mujoco module, or the test is skipped saying why."""
    mujoco = pytest.importorskip("mujoco", reason="the mujoco package is not installed here (pip install mujoco)")
    if not hasattr(mujoco, "MjModel"):
        pytest.skip("the mujoco package is only partly installed here (no MjModel)")
    return mujoco


def free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_the_mujoco_finger_feels_its_sphere_through_the_glove(sim_run):
    need_mujoco()
    port = free_udp_port()
    run = sim_run("--no-web", "--force-feedback", "--haptics-in", "127.0.0.1:0",
                  "--udp-out", f"127.0.0.1:{port}", "--script", "open-close", "--duration", "300")
    # The run calibrates the simulated glove first; generous deadline.
    addr, token = haptics_line(run, timeout_s=300)
    out = subprocess.run([sys.executable, str(CLIENT), "--stream-port", str(port), "--haptics", addr,
                          "--until-contacts", "20", "--duration", "200",
                          "--hello-timeout-s", "60"],
                         env=dict(os.environ, EXOGLOVE_TOKEN=token),
                         capture_output=True, text=True, timeout=240)
    assert out.returncode == 0, out.stdout + out.stderr + run.output()
    summary = json.loads(out.stdout.strip().splitlines()[-1])
    # Its finger has the hello's phalanx lengths (the glove's, not defaults).
    lengths = summary["phalanx_mm"]
    assert set(lengths) == {"mp", "pip", "dip"} and all(5 < v < 80 for v in lengths.values()), summary
    # The open-close script flexes past the sphere: contacts (it stops at 20,
    # long before the deadline), torque commands the glove accepted, and
    # nothing refused.
    assert summary["contact_poses"] >= 20 and summary["poses"] >= 20, summary
    assert max(summary["peak_torque_nmm"].values()) > 0.0, summary
    assert summary["accepted"] > 10 and summary["refused"] == 0, summary
    assert summary["released"] is True, summary


def test_the_finger_model_meets_its_sphere_at_the_contact_angle():
    mujoco = need_mujoco()
    sys.path.insert(0, str(CLIENT.parent))
    import exoglove_mujoco as client

    finger = client.Finger(mujoco, (45.6, 23.8, 16.4), contact_deg=20.0, object_radius_mm=15.0)
    free, n_free = finger.resisting_torques_nmm([math.radians(18.0)] * 3)
    assert n_free == 0 and free == [0.0, 0.0, 0.0]
    pressed, n = finger.resisting_torques_nmm([math.radians(22.0)] * 3)
    assert n > 0 and all(t > 0.0 for t in pressed), pressed
    # Deeper in, the contacts push harder on the MP joint.
    deeper, _ = finger.resisting_torques_nmm([math.radians(24.0)] * 3)
    assert deeper[0] > pressed[0]


def test_hello_without_the_fingers_lengths_is_an_error_naming_them():
    sys.path.insert(0, str(CLIENT.parent))
    import exoglove_mujoco as client

    with pytest.raises(ValueError, match=r"index\.dip"):
        client.phalanx_lengths_mm({"phalanx_mm": {"index": {"mp": 45.0, "pip": 24.0}}}, "index")
    assert client.phalanx_lengths_mm({"phalanx_mm": {"index": {"mp": 45.0, "pip": 24.0, "dip": 16.0}}},
                                     "index") == (45.0, 24.0, 16.0)
