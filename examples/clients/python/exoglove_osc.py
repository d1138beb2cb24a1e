#!/usr/bin/env python3
"""Receive exoglove's live stream as OSC over UDP (standard library only).

Start exoglove with ``--osc HOST:PORT``::

    exoglove run --device sim --no-web --osc 127.0.0.1:9000
    exoglove replay session.csv --osc 127.0.0.1:9000

What exoglove sends (``crates/edge/exoglove-publish/src/osc.rs``): every sample is
**one OSC bundle** in one UDP datagram, its time tag the sample's capture
time (NTP format), holding these messages:

===================================  =========  =====================================
address                              type tags  value
===================================  =========  =====================================
``/exoglove/frame``                  ``hhhh``   seq, device_time_us, capture_ns, session (int64)
``/exoglove/<finger>/<joint>``       ``f``      theta, radians (only when valid)
``/exoglove/<finger>/<joint>/alpha`` ``f``      link angle alpha, radians
``/exoglove/<finger>/<joint>/ok``    ``T``/``F`` whether theta is valid this sample
``/exoglove/force/<channel>``        ``f``      force-sensor reading, newtons
``/exoglove/skeleton/<joint>``       ``f``x8 T  with ``--skeleton openxr``: the OpenXR
                                                joint's position x y z (m), orientation
                                                x y z w, radius (m), measured
===================================  =========  =====================================

With ``--skeleton openxr`` each sample's line ends with the fingertips'
positions (``tips index (x y z) ... mm``, OpenXR hand space: +Y up, -Z
forward; ``fingertips_m`` with ``--json``). Two gloves in one run
(``exoglove run --hands``) put the hand after ``/exoglove`` in every address
(``/exoglove/left/frame``, ``/exoglove/left/index/pip``,
``/exoglove/left/force/0``, ``/exoglove/left/skeleton/index_tip``,
``/exoglove/left/hello``, ``/exoglove/left/status``); the joints are then
named ``left.index.pip``, the sample's ``hand`` is ``left``, and drops are
counted per hand (``trackers``).

An invalid joint sends no theta that sample (a client that maps the address
to a value keeps its last good one) and ``ok F``. OSC floats are 32-bit, so
theta arrives rounded to float32; use ``--udp-out`` for the full float64.

The decoder below is a complete OSC 1.0 reader for the argument types of
the spec (``i f s b h t d S c r m T F N I`` and arrays), nested bundles
included; messages at addresses it does not know are counted and skipped,
so a newer exoglove does not break it.

    python3 exoglove_osc.py --port 9000              # one line per sample, degrees
    python3 exoglove_osc.py --port 9000 --count 500 --json   # machine-readable, radians

Ctrl-C stops it and prints a summary on stderr.
"""

import argparse
import json
import math
import signal
import os
import socket
import struct
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from exoglove_udp import SequenceTracker  # noqa: E402  (same folder; same drop counting)

__all__ = ["OscError", "decode_packet", "ExogloveOscReceiver", "OscSample"]

# Seconds from the NTP epoch (1900) to the Unix epoch (1970).
_NTP_UNIX_S = 2208988800


class OscError(ValueError):
    """A datagram that is not well-formed OSC."""


def _string(data, i):
    end = data.find(b"\0", i)
    if end < 0:
        raise OscError("unterminated string")
    s = data[i:end].decode("utf-8", "replace")
    return s, (end + 4) & ~3  # the terminating NUL, padded to a multiple of 4


def _take(data, i, n):
    if i + n > len(data):
        raise OscError("truncated argument")
    return data[i : i + n], i + n


def decode_message(data):
    """``(address, [args])`` of one OSC message. int32/int64 -> int,
    float32/float64 -> float, T/F -> bool, N -> None, I -> math.inf,
    blob -> bytes, time tag -> (seconds, fraction), arrays -> lists."""
    address, i = _string(data, 0)
    if not address.startswith("/"):
        raise OscError(f"bad address {address!r}")
    if i >= len(data):
        return address, []  # no type tag string (very old senders)
    tags, i = _string(data, i)
    if not tags.startswith(","):
        raise OscError("no type tag string")
    args, stack = [], []
    for t in tags[1:]:
        if t == "i":
            b, i = _take(data, i, 4)
            v = struct.unpack(">i", b)[0]
        elif t == "f":
            b, i = _take(data, i, 4)
            v = struct.unpack(">f", b)[0]
        elif t in "sS":
            v, i = _string(data, i)
        elif t == "b":
            b, i = _take(data, i, 4)
            n = struct.unpack(">i", b)[0]
            if n < 0:
                raise OscError("negative blob size")
            v, _ = _take(data, i, n)
            i = (i + n + 3) & ~3
        elif t == "h":
            b, i = _take(data, i, 8)
            v = struct.unpack(">q", b)[0]
        elif t == "t":
            b, i = _take(data, i, 8)
            v = struct.unpack(">II", b)
        elif t == "d":
            b, i = _take(data, i, 8)
            v = struct.unpack(">d", b)[0]
        elif t in "crm":
            b, i = _take(data, i, 4)
            v = chr(struct.unpack(">I", b)[0]) if t == "c" else b
        elif t == "T":
            v = True
        elif t == "F":
            v = False
        elif t == "N":
            v = None
        elif t == "I":
            v = math.inf
        elif t == "[":
            stack.append(args)
            args = []
            continue
        elif t == "]":
            if not stack:
                raise OscError("unbalanced ]")
            inner, args = args, stack.pop()
            args.append(inner)
            continue
        else:
            raise OscError(f"unknown type tag {t!r}")
        args.append(v)
    if stack:
        raise OscError("unbalanced [")
    return address, args


def decode_packet(data):
    """A datagram as ``("message", address, args)`` or ``("bundle",
    timetag, [elements])`` (elements decoded the same way, recursively)."""
    if data.startswith(b"#bundle\0"):
        if len(data) < 16:
            raise OscError("truncated bundle header")
        timetag = struct.unpack(">II", data[8:16])
        elements, i = [], 16
        while i < len(data):
            b, i = _take(data, i, 4)
            n = struct.unpack(">i", b)[0]
            if n <= 0 or n % 4:
                raise OscError(f"bad bundle element size {n}")
            part, i = _take(data, i, n)
            elements.append(decode_packet(part))
        return ("bundle", timetag, elements)
    if data.startswith(b"/"):
        address, args = decode_message(data)
        return ("message", address, args)
    raise OscError("neither a message nor a bundle")


def timetag_unix_ns(timetag):
    """An NTP time tag ``(seconds, fraction)`` as ns since the Unix epoch
    (None for "immediately", (0, 1))."""
    sec, frac = timetag
    if (sec, frac) == (0, 1):
        return None
    return (sec - _NTP_UNIX_S) * 1_000_000_000 + (frac * 1_000_000_000 >> 32)


def _messages(packet):
    """Flattens a decoded packet into ``(address, args)``."""
    if packet[0] == "message":
        yield packet[1], packet[2]
    else:
        for e in packet[2]:
            yield from _messages(e)


class OscSample:
    """One sample assembled from one bundle. ``theta_rad`` holds only the
    joints valid this sample (exoglove sends no theta for an invalid one);
    ``ok`` and ``alpha_rad`` hold every joint. Joint names are exoglove's
    (``index.pip`` for ``/exoglove/index/pip``)."""

    __slots__ = (
        "seq",
        "device_time_us",
        "capture_ns",
        "timetag_ns",
        "theta_rad",
        "alpha_rad",
        "ok",
        "forces_n",
        "hand",
        "skeleton_m",
        "fingertips_m",
    )

    def __init__(self, seq, device_time_us, capture_ns, timetag_ns):
        self.seq = seq
        self.device_time_us = device_time_us
        self.capture_ns = capture_ns
        self.timetag_ns = timetag_ns
        self.theta_rad, self.alpha_rad, self.ok = {}, {}, {}
        self.forces_n = []
        #: The hand of a two-glove run's sample (``left``, ``right``), else None.
        self.hand = None
        #: With ``--skeleton openxr``: every OpenXR joint's position (m), by name.
        self.skeleton_m = {}
        #: ... and each fingertip's (``index`` for ``index_tip``), by finger.
        self.fingertips_m = {}


_FINGERS = ("thumb", "index", "middle", "ring", "little")
_HANDS = ("left", "right")


def _skeleton_joint(args):
    """The position (m) of a ``/exoglove/skeleton/<joint>`` message, or None."""
    nums = [a for a in args[:8] if isinstance(a, (int, float)) and not isinstance(a, bool)]
    if len(args) == 9 and len(nums) == 8 and isinstance(args[8], bool):
        return [float(v) for v in args[:3]]
    return None


def _number(args):
    if len(args) == 1 and isinstance(args[0], (int, float)) and not isinstance(args[0], bool):
        return float(args[0])
    return None


class ExogloveOscReceiver:
    """Listens on ``host:port`` (UDP) for exoglove's OSC bundles.

    ``samples()`` yields an :class:`OscSample` per bundle that holds a
    ``/exoglove/frame`` (duplicates skipped, drops counted in ``tracker``
    as the host counts them). ``last_theta_rad`` keeps every joint's last
    valid theta, as an OSC client mapping addresses to values would.
    Counters: ``malformed`` (datagrams that are not OSC), ``ignored``
    (``{address: count}`` of messages this client does not know, including
    any sent outside a bundle with a frame).
    """

    def __init__(self, host="127.0.0.1", port=9000, timeout=None):
        self.sock = socket.socket(socket.AF_INET6 if ":" in host else socket.AF_INET, socket.SOCK_DGRAM)
        try:
            self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1 << 20)
        except OSError:
            pass
        self.sock.bind((host, port))
        self.sock.settimeout(timeout)
        self.address = self.sock.getsockname()[:2]
        self.tracker = SequenceTracker()
        #: One tracker per hand of a two-glove run (None: a one-glove stream).
        self.trackers = {None: self.tracker}
        self.last_theta_rad = {}
        self.samples_received = 0
        self.malformed = 0
        self.ignored = {}

    def close(self):
        self.sock.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def _ignore(self, address):
        self.ignored[address] = self.ignored.get(address, 0) + 1

    def samples(self):
        while True:
            try:
                data = self.sock.recv(65536)
            except socket.timeout:
                return
            try:
                packet = decode_packet(data)
            except (OscError, struct.error):
                self.malformed += 1
                continue
            s = self._sample(packet)
            if s is not None and self.trackers.setdefault(s.hand, SequenceTracker()).observe(s.seq):
                self.samples_received += 1
                self.last_theta_rad.update(s.theta_rad)
                yield s

    def _sample(self, packet):
        msgs = list(_messages(packet))
        frames = {"/exoglove/frame"} | {f"/exoglove/{h}/frame" for h in _HANDS}
        frame = next((args for addr, args in msgs if addr in frames), None)
        if (
            packet[0] != "bundle"
            or frame is None
            or len(frame) < 3
            or not all(isinstance(v, int) and not isinstance(v, bool) for v in frame[:3])
        ):
            for addr, _ in msgs:
                self._ignore(addr)
            return None
        s = OscSample(frame[0] % (1 << 32), frame[1], frame[2], timetag_unix_ns(packet[1]))
        forces = {}
        for addr, args in msgs:
            parts = addr.split("/")  # ['', 'exoglove', ...]
            if addr in frames:
                if len(parts) == 4:
                    s.hand = parts[2]
                continue
            if len(parts) < 4 or parts[1] != "exoglove":
                self._ignore(addr)
                continue
            rest, prefix = parts[2:], ""
            if rest[0] in _HANDS and len(rest) >= 3:
                # Two gloves in one run: /exoglove/<hand>/...
                s.hand, prefix, rest = rest[0], rest[0] + ".", rest[1:]
            if len(rest) == 2 and rest[0] == "force" and rest[1].isdigit() and _number(args) is not None:
                forces[int(rest[1])] = _number(args)
                continue
            if len(rest) == 2 and rest[0] == "skeleton":
                position = _skeleton_joint(args)
                if position is None:
                    self._ignore(addr)
                    continue
                s.skeleton_m[rest[1]] = position
                finger, _, part = rest[1].partition("_")
                if part == "tip" and finger in _FINGERS:
                    s.fingertips_m[finger] = position
                continue
            joint = f"{prefix}{rest[0]}.{rest[1]}"
            if len(rest) == 2 and _number(args) is not None:
                s.theta_rad[joint] = _number(args)
            elif len(rest) == 3 and rest[2] == "alpha" and _number(args) is not None:
                s.alpha_rad[joint] = _number(args)
            elif len(rest) == 3 and rest[2] == "ok" and len(args) == 1 and isinstance(args[0], bool):
                s.ok[joint] = args[0]
            else:
                self._ignore(addr)
        for joint in s.theta_rad:
            s.ok.setdefault(joint, True)
        # A theta with `ok F` next to it would contradict the schema: trust ok.
        s.theta_rad = {j: v for j, v in s.theta_rad.items() if s.ok[j]}
        s.forces_n = [forces[i] for i in sorted(forces)]
        return s

    def summary(self):
        total = lambda k: sum(getattr(t, k) for t in self.trackers.values())  # noqa: E731
        return {
            "type": "summary",
            "samples": self.samples_received,
            "drops": total("drops"),
            "gaps": total("gaps"),
            "duplicates": total("duplicates"),
            "late": total("late"),
            "restarts": total("restarts"),
            "malformed": self.malformed,
            "ignored": dict(self.ignored),
        }


def _sample_line(s):
    parts = [f"seq {s.seq:>10}", f"t {s.device_time_us / 1e6:10.3f} s"]
    for name in sorted(s.ok):
        if name in s.theta_rad:
            parts.append(f"{name} {math.degrees(s.theta_rad[name]):6.1f}")
        else:
            parts.append(f"{name}     --")
    line = "  ".join(parts) + "  [deg]"
    if s.forces_n:
        line += "  forces " + " ".join(f"{f:.2f}" for f in s.forces_n) + " N"
    if s.fingertips_m:
        line += "  tips " + " ".join(
            f"{f} ({' '.join(f'{v * 1e3:.1f}' for v in p)})" for f, p in s.fingertips_m.items()
        ) + " mm"
    return line


def _sample_json(s):
    out = {
        "type": "sample",
        "seq": s.seq,
        "device_time_us": s.device_time_us,
        "capture_ns": s.capture_ns,
        "timetag_ns": s.timetag_ns,
        "theta_rad": s.theta_rad,
        "alpha_rad": s.alpha_rad,
        "ok": s.ok,
        "forces_n": s.forces_n,
    }
    if s.hand is not None:
        out["hand"] = s.hand
    if s.fingertips_m:
        out["fingertips_m"] = s.fingertips_m
    return out


def main(argv=None):
    p = argparse.ArgumentParser(description="Print exoglove's OSC stream (--osc).")
    p.add_argument("--host", default="127.0.0.1", help="address to listen on (default 127.0.0.1)")
    p.add_argument("--port", type=int, default=9000, help="UDP port (default 9000; 0 = any free port)")
    p.add_argument("--count", type=int, default=None, help="stop after this many samples")
    p.add_argument("--timeout", type=float, default=None, help="stop after this many seconds without a datagram")
    p.add_argument("--every", type=int, default=1, help="print every Nth sample (all are counted)")
    p.add_argument("--json", action="store_true", help="one JSON object per line on stdout (radians), summary last")
    args = p.parse_args(argv)
    # Ctrl-C raises KeyboardInterrupt even when started with SIGINT ignored
    # (a background job of a shell script): the summary is always printed.
    signal.signal(signal.SIGINT, signal.default_int_handler)

    rx = ExogloveOscReceiver(args.host, args.port, args.timeout)
    host, port = rx.address
    print(f"listening on osc/udp {host}:{port}", file=sys.stderr, flush=True)
    interrupted = False
    try:
        for s in rx.samples():
            n = rx.samples_received
            if (n - 1) % max(args.every, 1) == 0:
                print(json.dumps(_sample_json(s)) if args.json else _sample_line(s), flush=True)
            if args.count is not None and n >= args.count:
                break
    except KeyboardInterrupt:
        interrupted = True
    except BrokenPipeError:
        sys.stderr.close()
        return 0
    finally:
        rx.close()
    summary = rx.summary()
    if args.json:
        print(json.dumps(summary), flush=True)
    print(
        "{}{} samples, {} drops ({} gaps), {} duplicates, {} malformed, ignored addresses {}".format(
            "interrupted: " if interrupted else "",
            summary["samples"],
            summary["drops"],
            summary["gaps"],
            summary["duplicates"],
            summary["malformed"],
            summary["ignored"] or "none",
        ),
        file=sys.stderr,
        flush=True,
    )
    if args.count is not None and summary["samples"] < args.count and not interrupted:
        print(f"timed out after {summary['samples']} of {args.count} samples", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
