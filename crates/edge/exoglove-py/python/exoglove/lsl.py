"""``python -m exoglove.lsl``: the live stream of ``exoglove run`` as a Lab
Streaming Layer (LSL) outlet, so that LabRecorder and any LSL client record
the glove in sync with EEG, EMG and motion capture.

Two outlets:

- ``NAME`` (default ``exoglove``), type ``Mocap``: one ``double64`` channel
  per joint flexion angle, radians, labelled ``<finger>.<joint>.theta_rad``
  (``index.pip.theta_rad``), in the glove description's joint order (sorted
  by name when no ``hello`` arrived within ``hello_wait_s``). The XML description has each
  channel's label, unit (``radians``) and type, the device id and firmware,
  and each joint's l1, h1..h4 and calibration. A reading the glove marks
  invalid (``ok`` false) is NaN. The nominal rate is the device's: the
  median step of the device clock over the first samples (``--rate-hz``
  overrides it).
- ``NAME-markers``, type ``Markers``: one string channel, irregular rate;
  a JSON marker ``{"event": "calibration", ...}`` with the joints' h and
  E_max for the calibration in use when the bridge starts, and
  ``{"event": "recalibration", ...}`` whenever the run recalibrates. The
  calibration in use is marked again whenever a marker consumer (LabRecorder)
  connects, so a recording started after the bridge still has it.

Timestamps are the device clock mapped to LSL's ``local_clock()``:
``t = device_time_us * 1e-6 + offset``, where ``offset`` starts as the
smallest ``arrival - device time`` over the first second of samples
(arrival: when the receiving thread got the sample, on ``local_clock()``'s
scale) and then holds, so that samples keep the device's spacing exactly.
When a sample shows a lower latency than that, the offset slews down to it,
by at most ``SLEW_FRACTION`` of each device step (timestamps stay strictly
increasing, each step within 10 % of the device's); when the device clock
restarts it is estimated anew. (A device clock slower than the host's is
not followed: its samples drift earlier, by its rate error.)

Usage::

    exoglove run --device sim &                     # dashboard on 8080
    python -m exoglove.lsl                          # ws://127.0.0.1:8080/ws
    python -m exoglove.lsl --udp-port 9000          # with exoglove run --udp-out 127.0.0.1:9000
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from typing import Any, Dict, List, Optional, Sequence, Tuple

from .stream import Stream

#: Samples whose device-clock steps give the nominal rate.
RATE_WINDOW = 100
#: Device time over which the clock offset is first estimated, seconds.
OFFSET_WINDOW_S = 1.0
#: The most the clock offset slews per sample, as a fraction of the device step.
SLEW_FRACTION = 0.1


def channel_labels(joints: Sequence[str]) -> List[str]:
    """The Mocap outlet's channel labels for ``joints``: ``<joint>.theta_rad``."""
    return [f"{j}.theta_rad" for j in joints]


def nominal_rate_hz(device_times_us: Sequence[int]) -> float:
    """The device's sample rate from its clock: 1e6 / the median positive
    step of ``device_times_us``, rounded to 1 mHz."""
    steps = [b - a for a, b in zip(device_times_us, device_times_us[1:]) if b > a]
    if not steps:
        raise ValueError("the device clock did not advance over the first samples: no rate")
    return round(1e6 / statistics.median(steps), 3)


class DeviceClockMap:
    """Maps device time to the receiver's clock (see the module docs):
    ``t = device_time_us * 1e-6 + offset``, the offset starting at the
    lowest latency of the first samples, slewing down (by at most
    ``SLEW_FRACTION`` of each device step) to any lower latency seen later,
    re-estimated when the device clock restarts."""

    def __init__(self, first: Sequence[Tuple[float, int]]) -> None:
        """``first``: ``(arrival_s, device_time_us)`` of the first samples."""
        if not first:
            raise ValueError("the clock map needs at least one sample")
        self.offset = min(a - d * 1e-6 for a, d in first)
        self._target = self.offset
        self._last_us: Optional[int] = None

    def stamp(self, arrival_s: float, device_time_us: int) -> float:
        """The timestamp of a sample that arrived at ``arrival_s``."""
        latency = arrival_s - device_time_us * 1e-6
        last = self._last_us
        if last is not None and device_time_us < last:
            self.offset = self._target = latency  # the device clock restarted
        else:
            self._target = min(self._target, latency)
            if last is not None and self.offset > self._target:
                step_s = (device_time_us - last) * 1e-6
                self.offset -= min(self.offset - self._target, SLEW_FRACTION * step_s)
        self._last_us = device_time_us
        return device_time_us * 1e-6 + self.offset


def _joint_order(stream: Stream, sample: Dict[str, Any]) -> List[str]:
    names = set(sample["joints"])
    if stream.hello is not None:
        order = [j["name"] for j in stream.hello.get("joints", []) if j["name"] in names]
        if set(order) == names:
            return order
    return sorted(names)


def _calibration_marker(event: str, hello: Dict[str, Any]) -> str:
    return json.dumps(
        {
            "event": event,
            "device_id": hello.get("device_id"),
            "joints": [
                {k: j.get(k) for k in ("name", "l1_mm", "h_mm", "calibrated", "e_max_deg")}
                for j in hello.get("joints", [])
            ],
            "phalanx_mm": hello.get("phalanx_mm", {}),
        },
        sort_keys=True,
    )


class Bridge:
    """Pushes the samples of ``stream`` to an LSL outlet (see the module docs)."""

    def __init__(self, stream: Stream, name: str = "exoglove", rate_hz: Optional[float] = None,
                 source_id: Optional[str] = None, hello_wait_s: float = 2.0) -> None:
        import pylsl  # imported here: the rest of the package works without it

        self._lsl = pylsl
        self.stream = stream
        self.name = name
        self.rate_hz = rate_hz
        self.source_id = source_id
        self.hello_wait_s = hello_wait_s
        self.outlet: Any = None
        self.markers: Any = None
        self.joints: List[str] = []
        self.pushed = 0
        self.clock: Optional[DeviceClockMap] = None
        self._to_lsl = 0.0
        self._hellos_seen = 0
        self._had_consumers = False

    def _open(self, first: List[Any]) -> None:
        """Opens both outlets from the first ``(arrival_s, sample)`` pairs."""
        lsl = self._lsl
        self.joints = _joint_order(self.stream, first[-1][1])
        rate = self.rate_hz if self.rate_hz is not None else nominal_rate_hz([m["device_time_us"] for _, m in first])
        self.rate_hz = rate
        hello = self.stream.hello or {}
        sid = self.source_id or f"exoglove-{hello.get('device_id') or 'unknown'}"
        info = lsl.StreamInfo(self.name, "Mocap", len(self.joints), rate, lsl.cf_double64, sid)
        desc = info.desc()
        chans = desc.append_child("channels")
        for label in channel_labels(self.joints):
            ch = chans.append_child("channel")
            ch.append_child_value("label", label)
            ch.append_child_value("unit", "radians")
            ch.append_child_value("type", "JointAngle")
        acq = desc.append_child("acquisition")
        acq.append_child_value("manufacturer", "exoglove")
        acq.append_child_value("model", "exoskeleton force-feedback data glove")
        acq.append_child_value("device_id", str(hello.get("device_id")))
        acq.append_child_value("firmware", str(hello.get("firmware")))
        acq.append_child_value("clock", "device_time_us * 1e-6 + offset (lowest observed latency)")
        geo = desc.append_child("joints")
        by_name = {j["name"]: j for j in hello.get("joints", [])}
        for name in self.joints:
            j = geo.append_child("joint")
            j.append_child_value("name", name)
            if name in by_name:
                info_j = by_name[name]
                j.append_child_value("l1_mm", repr(info_j["l1_mm"]))
                j.append_child_value("h_mm", ",".join(repr(h) for h in info_j["h_mm"]))
                j.append_child_value("calibrated", str(bool(info_j.get("calibrated"))).lower())
        self.outlet = lsl.StreamOutlet(info)
        minfo = lsl.StreamInfo(f"{self.name}-markers", "Markers", 1, lsl.IRREGULAR_RATE, lsl.cf_string, f"{sid}-markers")
        minfo.desc().append_child_value("content", "calibration events (JSON)")
        self.markers = lsl.StreamOutlet(minfo)
        # time.monotonic() (the arrivals) on local_clock()'s scale.
        self._to_lsl = lsl.local_clock() - time.monotonic()
        self.clock = DeviceClockMap([(t + self._to_lsl, m["device_time_us"]) for t, m in first])

    def _markers(self) -> None:
        hellos = self.stream.hellos
        while self._hellos_seen < len(hellos):
            _, hello = hellos[self._hellos_seen]
            event = "calibration" if self._hellos_seen == 0 else "recalibration"
            self.markers.push_sample([_calibration_marker(event, hello)], self._lsl.local_clock())
            self._hellos_seen += 1
        if self.pushed % 100 == 0:
            consumers = self.markers.have_consumers()
            if consumers and not self._had_consumers and hellos:
                self.markers.push_sample([_calibration_marker("calibration", hellos[-1][1])], self._lsl.local_clock())
            self._had_consumers = consumers

    def _push(self, arrival_s: float, m: Dict[str, Any]) -> None:
        t = self.clock.stamp(arrival_s + self._to_lsl, m["device_time_us"])
        nan = float("nan")
        values = []
        for name in self.joints:
            v = m["joints"].get(name)
            values.append(v["theta_rad"] if v is not None and v.get("ok") else nan)
        self.outlet.push_sample(values, t)
        self.pushed += 1

    def run(self, duration_s: Optional[float] = None, idle_timeout_s: float = 30.0,
            on_open: Any = None) -> int:
        """Bridges until the stream ends, ``duration_s`` passes (from the first
        sample) or no sample comes for ``idle_timeout_s``; returns the samples pushed."""
        first: List[Any] = []
        end: Optional[float] = None
        for arrival, m in self.stream.samples(timeout_s=idle_timeout_s, with_arrival=True):
            if self.outlet is None:
                first.append((arrival, m))
                span_s = (m["device_time_us"] - first[0][1]["device_time_us"]) * 1e-6
                if len(first) < RATE_WINDOW or span_s < OFFSET_WINDOW_S:
                    continue
                if self.hello_wait_s > 0 and self.stream.hello is None and self.stream.transport == "ws":
                    self.stream.wait_for_hello(self.hello_wait_s)
                self._open(first)
                if on_open is not None:
                    on_open(self)
                end = None if duration_s is None else time.monotonic() + duration_s
                for a_s, f in first:
                    self._push(a_s, f)
                first = []
            else:
                self._push(arrival, m)
            self._markers()
            if end is not None and time.monotonic() >= end:
                break
        return self.pushed


def main(argv: Optional[Sequence[str]] = None) -> int:
    p = argparse.ArgumentParser(prog="python -m exoglove.lsl", description=__doc__.split("\n\n")[0])
    src = p.add_mutually_exclusive_group()
    src.add_argument("--ws", metavar="URL", default=None,
                     help="WebSocket of exoglove run (default ws://127.0.0.1:8080/ws)")
    src.add_argument("--udp-port", type=int, metavar="PORT",
                     help="listen on 127.0.0.1:PORT for exoglove run --udp-out 127.0.0.1:PORT instead")
    p.add_argument("--name", default="exoglove", help="LSL stream name (markers: NAME-markers)")
    p.add_argument("--source-id", default=None, help="LSL source id (default exoglove-<device id>)")
    p.add_argument("--rate-hz", type=float, default=None, help="nominal rate (default: from the device clock)")
    p.add_argument("--duration-s", type=float, default=None, help="stop after this many seconds")
    p.add_argument("--idle-timeout-s", type=float, default=30.0, help="stop after this long without a sample")
    p.add_argument("-q", "--quiet", action="store_true")
    a = p.parse_args(argv)
    if a.rate_hz is not None and not (a.rate_hz > 0):
        p.error(f"--rate-hz = {a.rate_hz} must be > 0")
    try:
        import pylsl  # noqa: F401
    except ImportError as e:
        print(f"error: pylsl is needed for the LSL bridge (pip install pylsl): {e}", file=sys.stderr)
        return 2
    try:
        stream = Stream.udp(a.udp_port) if a.udp_port is not None else Stream.websocket(a.ws or "ws://127.0.0.1:8080/ws")
    except (OSError, ValueError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2

    def opened(b: Bridge) -> None:
        if not a.quiet:
            print(f"lsl: outlet {b.name!r} (Mocap, {len(b.joints)} channels, {b.rate_hz:g} Hz) and "
                  f"{b.name + '-markers'!r} (Markers)", flush=True)

    with stream:
        bridge = Bridge(stream, name=a.name, rate_hz=a.rate_hz, source_id=a.source_id)
        try:
            n = bridge.run(duration_s=a.duration_s, idle_timeout_s=a.idle_timeout_s, on_open=opened)
        except KeyboardInterrupt:
            n = bridge.pushed
    if not a.quiet:
        print(f"lsl: pushed {n} samples; stream gaps {stream.gaps} ({stream.lost} samples lost)", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
