#!/usr/bin/env python3
"""Receive exoglove's live stream as JSON lines over UDP (standard library only).

exoglove sends every message as one line of JSON in one UDP datagram when
started with ``--udp-out HOST:PORT``::

    exoglove run --device sim --no-web --udp-out 127.0.0.1:9001
    exoglove replay session.csv --udp-out 127.0.0.1:9001

Each line carries a ``"type"``: ``sample`` (every frame), ``hello`` (the
calibration, device and joints; ``exoglove replay`` sends the recorded one
first when the recording has a ``FILE.hello.json`` sidecar) and ``status``
(pipeline health). Any other type is counted and skipped, so a newer
exoglove does not break this client. Angles are radians on the wire; this
script converts to degrees only when printing for a person.

With ``exoglove run --skeleton openxr`` every sample carries the OpenXR hand
skeleton: each sample's line then ends with the fingertips' positions
(``tips index (x y z) ... mm``, OpenXR hand space: +Y up, -Z forward;
``fingertips_m`` in metres with ``--json``).

As a library::

    from exoglove_udp import ExogloveUdpReceiver
    with ExogloveUdpReceiver(port=9001) as rx:
        for sample in rx.samples():
            print(sample.seq, sample.theta_rad["index.pip"], sample.ok["index.pip"])

As a program::

    python3 exoglove_udp.py --port 9001               # one line per sample, degrees
    python3 exoglove_udp.py --port 9001 --every 100   # every 100th sample
    python3 exoglove_udp.py --port 9001 --count 500 --json   # machine-readable, radians

Ctrl-C stops it and prints a summary (samples, drops, ...) on stderr.
"""

import argparse
import json
import math
import signal
import socket
import sys

__all__ = ["ExogloveUdpReceiver", "Sample", "SequenceTracker", "SCHEMA_VERSION"]

#: The schema version this client was written for (``hello.schema_version``).
SCHEMA_VERSION = 1

_U32 = 1 << 32
_HALF = 1 << 31


class SequenceTracker:
    """Counts drops from the 32-bit wrapping ``seq`` the way exoglove's host does.

    A port of ``exoglove_protocol::SequenceTracker`` as the device session
    uses it: a number ahead of the highest one seen by ``k`` counts ``k - 1``
    drops (wrapping past 2**32 - 1 to 0 is in order); a number seen before
    (within the last 128) or somewhat behind (up to 1024) is a duplicate or
    a stale one and is skipped; a late number not seen before is accepted
    but not subtracted from the drops (as on the host); a number more than
    1024 behind means the sender restarted its numbering (a new ``exoglove
    run`` or a replay started again) and counting goes on from it. A
    ``hello`` starts a stream: the receiver calls ``reset()`` on it.

    Over UDP the drops include datagrams lost between exoglove and this
    client, on top of the frames the host itself lost from the glove
    (``status.drops``).
    """

    REORDER_WINDOW = 128
    RESTART_AFTER = 1024

    def __init__(self):
        self.reset()
        self.drops = 0
        self.gaps = 0
        self.duplicates = 0
        self.late = 0
        self.restarts = 0

    def reset(self):
        """Forgets the stream (a new one starts), keeping the counters."""
        self.highest = None
        self.seen = 0  # bit i set: highest - i was seen
        self.tracked = 0

    def observe(self, seq):
        """Classifies ``seq``; returns True when the sample is to be used."""
        if self.highest is None:
            self.highest, self.seen, self.tracked = seq, 1, 1
            return True
        ahead = (seq - self.highest) % _U32
        if 0 < ahead < _HALF:
            self.seen = (0 if ahead >= self.REORDER_WINDOW else self.seen << ahead) | 1
            self.seen &= (1 << self.REORDER_WINDOW) - 1
            self.tracked = min(self.tracked + ahead, self.REORDER_WINDOW)
            self.highest = seq
            if ahead > 1:
                self.gaps += 1
                self.drops += ahead - 1
            return True
        behind = (self.highest - seq) % _U32
        if behind < self.tracked:
            bit = 1 << behind
            if self.seen & bit:
                self.duplicates += 1
                return False
            self.seen |= bit
            self.late += 1
            return True
        if behind <= self.RESTART_AFTER:
            self.duplicates += 1  # stale: cannot tell; the host skips it too
            return False
        self.restarts += 1
        self.highest, self.seen, self.tracked = seq, 1, 1
        return True


class Sample:
    """One ``sample`` message. Angles in radians; ``theta_rad[j]`` is
    meaningful only when ``ok[j]`` (it may be ``None`` or 0 otherwise)."""

    __slots__ = (
        "hand",
        "seq",
        "session",
        "device_time_us",
        "capture_ns",
        "publish_ns",
        "theta_rad",
        "alpha_rad",
        "ok",
        "forces_n",
        "force",
        "fingertips_m",
        "raw",
    )

    def __init__(self, msg):
        # Raises KeyError/TypeError/ValueError on a message that does not fit
        # the schema; the receiver counts it as malformed.
        #: The hand of a two-glove run's sample (``left``, ``right``), else None;
        #: its joints are then named ``left.index.pip``.
        self.hand = msg.get("hand")
        self.seq = _uint(msg["seq"])
        #: Device session: one more on every reconnect of the glove, whose
        #: seq then starts over; (session, seq) names a sample.
        self.session = _uint(msg.get("session", 0))
        self.device_time_us = _uint(msg["device_time_us"])
        self.capture_ns = _uint(msg.get("capture_ns", 0))
        self.publish_ns = _uint(msg.get("publish_ns", 0))
        joints = msg["joints"]
        if not isinstance(joints, dict):
            raise TypeError("joints is not an object")
        self.theta_rad, self.alpha_rad, self.ok = {}, {}, {}
        for name, j in joints.items():
            self.theta_rad[name] = _num(j.get("theta_rad"))
            self.alpha_rad[name] = _num(j.get("alpha_rad"))
            self.ok[name] = j.get("ok") is True and self.theta_rad[name] is not None
        forces = msg.get("forces_n") or []
        self.forces_n = [_num(f) for f in forces]
        #: Force-feedback state (``exoglove run --force-feedback``), or None.
        self.force = msg.get("force")
        #: With ``exoglove run --skeleton openxr``: each fingertip's position
        #: in OpenXR hand space (metres; +Y up, -Z forward), by finger.
        self.fingertips_m = _fingertips(msg.get("skeleton"))
        #: The whole decoded message, for fields this client does not know.
        self.raw = msg

    def valid_theta_rad(self):
        """theta of the joints whose reading is valid this sample."""
        return {k: v for k, v in self.theta_rad.items() if self.ok[k]}


_FINGERS = ("thumb", "index", "middle", "ring", "little")


def _fingertips(skeleton):
    if not isinstance(skeleton, dict) or not isinstance(skeleton.get("joints"), list):
        return {}
    tips = {}
    for j in skeleton["joints"]:
        name = j.get("name", "") if isinstance(j, dict) else ""
        finger, _, part = name.partition("_")
        p = j.get("position_m") if part == "tip" else None
        if finger in _FINGERS and isinstance(p, list) and len(p) == 3:
            tips[finger] = [_num(v) for v in p]
    return tips


def _uint(v):
    if isinstance(v, bool) or not isinstance(v, int) or v < 0:
        raise ValueError(f"not an unsigned integer: {v!r}")
    return v


def _num(v):
    """A JSON number as float; None for null (serde writes NaN as null)."""
    if v is None:
        return None
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise ValueError(f"not a number: {v!r}")
    return float(v)


class ExogloveUdpReceiver:
    """Listens on ``host:port`` (UDP) for exoglove's JSON lines.

    ``events()`` yields ``(type, payload)`` for every message: ``("sample",
    Sample)``, ``("hello", dict)``, ``("status", dict)``; ``samples()`` yields
    just the samples. The latest ``hello`` and ``status`` are kept in
    ``self.hello`` / ``self.status``. Counters: ``tracker`` (drops,
    duplicates), ``malformed`` (datagrams that are not JSON or not the
    schema), ``ignored`` (``{type: count}`` of message types this client
    does not know).

    ``timeout``: seconds without a datagram after which the generators stop
    (None: wait for ever). ``port=0`` picks a free port (see ``address``).
    """

    def __init__(self, host="127.0.0.1", port=9001, timeout=None):
        self.sock = socket.socket(socket.AF_INET6 if ":" in host else socket.AF_INET, socket.SOCK_DGRAM)
        try:
            # 1 kHz bursts: a larger receive buffer keeps the kernel from dropping.
            self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1 << 20)
        except OSError:
            pass
        self.sock.bind((host, port))
        self.sock.settimeout(timeout)
        self.address = self.sock.getsockname()[:2]
        #: Drop counting of a one-glove stream; ``trackers`` has one per hand
        #: of a two-glove run (the gloves number their samples independently).
        self.tracker = SequenceTracker()
        self.trackers = {None: self.tracker}
        self._session = {}
        self.hello = None
        self.status = None
        self.samples_received = 0
        self.malformed = 0
        self.ignored = {}
        self.timed_out = False

    def close(self):
        self.sock.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def events(self):
        """Yields ``(type, payload)`` per message; stops on the timeout."""
        while True:
            try:
                data = self.sock.recv(65536)
            except socket.timeout:
                self.timed_out = True
                return
            # One line per datagram; tolerate several, or none, per datagram.
            for line in data.split(b"\n"):
                if line.strip():
                    ev = self._decode(line)
                    if ev is not None:
                        yield ev

    def samples(self):
        """Yields every sample (duplicates skipped)."""
        for kind, payload in self.events():
            if kind == "sample":
                yield payload

    def _decode(self, line):
        try:
            msg = json.loads(line.decode("utf-8"))
        except (UnicodeDecodeError, ValueError):
            self.malformed += 1
            return None
        if not isinstance(msg, dict) or not isinstance(msg.get("type"), str):
            self.malformed += 1
            return None
        kind = msg["type"]
        if kind == "sample":
            try:
                s = Sample(msg)
            except (KeyError, TypeError, ValueError, AttributeError):
                self.malformed += 1
                return None
            tracker = self._tracker(s.hand)
            if s.session != self._session.get(s.hand):
                # A new device session (the glove reconnected): its seq
                # starts over, which is not a gap.
                if s.hand in self._session:
                    tracker.reset()
                self._session[s.hand] = s.session
            if not tracker.observe(s.seq):
                return None
            self.samples_received += 1
            return ("sample", s)
        if kind == "hello":
            self.hello = msg
            # A hello starts a stream (a new run, a replay): its numbering
            # may start over, so the next seq is taken as the first.
            self._tracker(msg.get("hand")).reset()
            return ("hello", msg)
        if kind == "status":
            self.status = msg
            return ("status", msg)
        # Forward compatibility: a message type from a newer exoglove.
        self.ignored[kind] = self.ignored.get(kind, 0) + 1
        return None

    def _tracker(self, hand):
        """The sequence tracker of ``hand`` (None: a one-glove stream)."""
        if hand not in self.trackers:
            self.trackers[hand] = SequenceTracker()
        return self.trackers[hand]

    def summary(self):
        """Counters as a dict (unit-free counts), summed over the hands."""
        total = lambda k: sum(getattr(t, k) for t in self.trackers.values())  # noqa: E731
        return {
            "type": "summary",
            "samples": self.samples_received,
            "drops": total("drops"),
            "gaps": total("gaps"),
            "duplicates": total("duplicates"),
            "late": total("late"),
            "restarts": total("restarts"),
            "hello": self.hello is not None,
            "status": self.status is not None,
            "malformed": self.malformed,
            "ignored": dict(self.ignored),
        }


def _deg(rad):
    return math.degrees(rad)


def _describe_hello(h):
    joints = h.get("joints") or []
    cal = sum(1 for j in joints if isinstance(j, dict) and j.get("calibrated"))
    version = h.get("schema_version")
    note = ""
    if isinstance(version, int) and version > SCHEMA_VERSION:
        note = f" (newer than this client's {SCHEMA_VERSION}: unknown fields are ignored)"
    return (
        f"hello: exoglove {h.get('software_version', '?')}, schema {version}{note}, "
        f"device {h.get('device_id') or '-'}, firmware {h.get('firmware') or '-'}, "
        f"{len(joints)} joints ({cal} calibrated)"
    )


def _describe_status(s):
    return (
        "status: {} {:.0f} Hz, host drops {}, corrupt {}, latency p50 {:.0f} us p99 {:.0f} us{}".format(
            "connected" if s.get("connected") else "DISCONNECTED",
            s.get("rate_hz") or 0.0,
            s.get("drops"),
            s.get("corrupt_frames"),
            s.get("latency_p50_us") or 0.0,
            s.get("latency_p99_us") or 0.0,
            f" ({s['note']})" if s.get("note") else "",
        )
    )


def _joint_order(s, hello):
    """The hello's joint order (the glove description's: mp, pip, dip) when
    known, else name order; joints the hello does not list come last."""
    order = [j.get("name") for j in (hello or {}).get("joints") or [] if isinstance(j, dict)]
    known = [n for n in order if n in s.theta_rad]
    return known + sorted(n for n in s.theta_rad if n not in known)


def _sample_line(s, hello=None):
    parts = [f"seq {s.seq:>10}", f"t {s.device_time_us / 1e6:10.3f} s"]
    for name in _joint_order(s, hello):
        if s.ok[name]:
            parts.append(f"{name} {_deg(s.theta_rad[name]):6.1f}")
        else:
            parts.append(f"{name}     --")
    line = "  ".join(parts) + "  [deg]"
    if s.forces_n:
        line += "  forces " + " ".join("--" if f is None else f"{f:.2f}" for f in s.forces_n) + " N"
    if s.fingertips_m:
        line += "  tips " + " ".join(
            f"{f} ({' '.join('--' if v is None else f'{v * 1e3:.1f}' for v in p)})"
            for f, p in s.fingertips_m.items()
        ) + " mm"
    return line


def _sample_json(s):
    out = {
        "type": "sample",
        "seq": s.seq,
        "device_time_us": s.device_time_us,
        "capture_ns": s.capture_ns,
        "theta_rad": s.theta_rad,
        "ok": s.ok,
        "forces_n": s.forces_n,
    }
    if s.hand is not None:
        out["hand"] = s.hand
    if s.force is not None:
        out["force"] = s.force
    if s.fingertips_m:
        out["fingertips_m"] = s.fingertips_m
    return out


def main(argv=None):
    p = argparse.ArgumentParser(description="Print exoglove's UDP JSON-lines stream (--udp-out).")
    p.add_argument("--host", default="127.0.0.1", help="address to listen on (default 127.0.0.1)")
    p.add_argument("--port", type=int, default=9001, help="UDP port (default 9001; 0 = any free port)")
    p.add_argument("--count", type=int, default=None, help="stop after this many samples")
    p.add_argument("--timeout", type=float, default=None, help="stop after this many seconds without a datagram")
    p.add_argument("--every", type=int, default=1, help="print every Nth sample (all are counted)")
    p.add_argument("--json", action="store_true", help="one JSON object per line on stdout (radians), summary last")
    args = p.parse_args(argv)
    # Ctrl-C raises KeyboardInterrupt even when started with SIGINT ignored
    # (a background job of a shell script): the summary is always printed.
    signal.signal(signal.SIGINT, signal.default_int_handler)

    def emit(obj):
        print(obj if isinstance(obj, str) else json.dumps(obj), flush=True)

    rx = ExogloveUdpReceiver(args.host, args.port, args.timeout)
    host, port = rx.address
    print(f"listening on udp {host}:{port}", file=sys.stderr, flush=True)
    interrupted = False
    try:
        n = 0
        for kind, payload in rx.events():
            if kind == "sample":
                n += 1
                if (n - 1) % max(args.every, 1) == 0:
                    emit(_sample_json(payload) if args.json else _sample_line(payload, rx.hello))
                if args.count is not None and n >= args.count:
                    break
            elif kind == "hello":
                if args.json:
                    emit({"type": "hello", "schema_version": payload.get("schema_version"),
                          "joints": [j.get("name") for j in payload.get("joints") or [] if isinstance(j, dict)]})
                else:
                    emit(_describe_hello(payload))
            elif kind == "status":
                emit(payload if args.json else _describe_status(payload))
    except KeyboardInterrupt:
        interrupted = True
    except BrokenPipeError:
        # stdout closed (e.g. piped into `head`): stop quietly.
        sys.stderr.close()
        return 0
    finally:
        rx.close()
    summary = rx.summary()
    if args.json:
        emit(summary)
    print(
        "{}{} samples, {} drops ({} gaps), {} duplicates, {} malformed, ignored types {}".format(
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
