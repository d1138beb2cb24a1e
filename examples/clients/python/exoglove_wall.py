#!/usr/bin/env python3
"""A virtual wall for one finger joint, through exoglove's haptics commands
(standard library only; docs/haptics.md has every message).

It reads the live stream (JSON lines over UDP, ``--udp-out``), and while the
joint flexes past the wall it sends a force proportional to the penetration
(``--haptics-in``), every ``--period-ms``; on exit (``--duration``, Ctrl-C,
SIGTERM) it releases the glove::

    exoglove run --device sim --force-feedback --udp-out 127.0.0.1:9001 --haptics-in 127.0.0.1:9010
    python3 exoglove_wall.py --stream-port 9001 --haptics 127.0.0.1:9010 --token TOKEN

The token is the run's (printed by ``exoglove run``; in the run file
``run-PORT.json``, key ``token``): pass ``--token``, ``--run-file`` or set
``EXOGLOVE_TOKEN``. At the end it prints one JSON line: commands sent,
accepted, refused (with the reasons seen), the largest force asked, and
whether the release was accepted.
"""

import argparse
import json
import math
import os
import signal
import socket
import sys
import time


def parse_args(argv):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--stream-port", type=int, default=9001, help="UDP port exoglove's --udp-out sends to")
    p.add_argument("--haptics", default="127.0.0.1:9010", help="exoglove's --haptics-in address")
    p.add_argument("--token", default=os.environ.get("EXOGLOVE_TOKEN"), help="the run's token")
    p.add_argument("--run-file", help="read the token from this run file")
    p.add_argument("--joint", default="index.pip")
    p.add_argument("--wall-deg", type=float, default=30.0, help="flexion where the wall is")
    p.add_argument("--stiffness-n-per-deg", type=float, default=0.2)
    p.add_argument("--max-force-n", type=float, default=5.0)
    p.add_argument("--period-ms", type=float, default=10.0, help="how often to send")
    p.add_argument("--ttl-ms", type=int, default=100, help="lease of each command")
    p.add_argument("--duration", type=float, help="seconds, then release and exit")
    p.add_argument("--name", default="virtual-wall")
    return p.parse_args(argv)


def wall_force_n(theta_deg, wall_deg, k_n_per_deg, max_n):
    """The wall's force for a flexion: proportional to the penetration, capped."""
    pen = theta_deg - wall_deg
    if not math.isfinite(pen) or pen <= 0.0:
        return 0.0
    return min(k_n_per_deg * pen, max_n)


def last_sample(data):
    """The last ``sample`` message of one stream datagram (JSON lines), or None."""
    sample = None
    for line in data.decode("utf-8", "replace").splitlines():
        try:
            m = json.loads(line)
        except ValueError:
            continue
        if m.get("type") == "sample":
            sample = m
    return sample


class Haptics:
    def __init__(self, addr, token):
        host, port = addr.rsplit(":", 1)
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.connect((host, int(port)))
        self.sock.setblocking(False)
        self.token = token
        self.id = 0
        self.sent = self.accepted = self.refused = 0
        self.reasons = {}
        self.pending = {}

    def send(self, msg):
        self.id += 1
        msg = dict(msg, token=self.token, id=self.id)
        self.sock.send(json.dumps(msg).encode())
        self.sent += 1
        self.pending[self.id] = msg["op"]
        return self.id

    def poll(self):
        """Reads the answers that arrived; returns them."""
        out = []
        while True:
            try:
                data = self.sock.recv(65536)
            except (BlockingIOError, InterruptedError):
                return out
            except ConnectionRefusedError:
                return out
            for line in data.decode("utf-8", "replace").splitlines():
                try:
                    a = json.loads(line)
                except ValueError:
                    continue
                self.pending.pop(a.get("ack"), None)
                if a.get("ok"):
                    self.accepted += 1
                else:
                    self.refused += 1
                    code = a.get("code", "?")
                    self.reasons[code] = self.reasons.get(code, 0) + 1
                out.append(a)

    def wait(self, msg_id, timeout_s=2.0):
        end = time.monotonic() + timeout_s
        while time.monotonic() < end:
            for a in self.poll():
                if a.get("ack") == msg_id:
                    return a
            time.sleep(0.002)
        return None


def main(argv=None):
    args = parse_args(argv if argv is not None else sys.argv[1:])
    token = args.token
    if args.run_file:
        with open(args.run_file) as f:
            token = json.load(f)["token"]
    if not token:
        print("exoglove_wall.py: no token (--token, --run-file or EXOGLOVE_TOKEN)", file=sys.stderr)
        return 2
    stream = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    stream.bind(("127.0.0.1", args.stream_port))
    stream.settimeout(0.1)
    h = Haptics(args.haptics, token)
    stop = {"now": False}

    def on_signal(_sig, _frame):
        stop["now"] = True

    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)
    claimed = False
    claim_id = None
    last_send = 0.0
    peak = 0.0
    start = time.monotonic()
    try:
        while not stop["now"]:
            if args.duration is not None and time.monotonic() - start >= args.duration:
                break
            try:
                data = stream.recv(65536)
            except socket.timeout:
                h.poll()
                continue
            sample = last_sample(data)
            for a in h.poll():
                if a.get("ack") == claim_id:
                    claimed = bool(a.get("ok"))
                    claim_id = None
                elif a.get("code") in ("not_holder",):
                    claimed = False
            if sample is None:
                continue
            now = time.monotonic()
            if now - last_send < args.period_ms / 1000.0:
                continue
            last_send = now
            if not claimed:
                if claim_id is None:
                    claim_id = h.send({"op": "claim", "client": args.name, "ttl_ms": 1000})
                continue
            j = sample.get("joints", {}).get(args.joint)
            if not j or not j.get("ok"):
                continue
            f = wall_force_n(math.degrees(j["theta_rad"]), args.wall_deg,
                             args.stiffness_n_per_deg, args.max_force_n)
            peak = max(peak, f)
            if f > 0.0:
                h.send({"op": "force", "joint": args.joint, "force_n": round(f, 4), "ttl_ms": args.ttl_ms})
            else:
                # Free: keep the claim alive without force (a released brake).
                h.send({"op": "brake", "joint": args.joint, "lock": False, "ttl_ms": args.ttl_ms})
    finally:
        rid = h.send({"op": "release"})
        a = h.wait(rid)
        print(json.dumps({
            "sent": h.sent,
            "accepted": h.accepted,
            "refused": h.refused,
            "refusals": h.reasons,
            "peak_force_n": peak,
            "released": bool(a and a.get("ok")),
        }))
    return 0


if __name__ == "__main__":
    sys.exit(main())
