#!/usr/bin/env python3
"""A MuJoCo finger posed from the live glove, whose contact forces become
exoglove haptics commands (needs ``pip install mujoco numpy``; docs/haptics.md
has every message).

The model (MJCF, built from the stream's ``hello``) is one finger: three
phalanges as capsules, with the calibrated phalanx lengths, on hinges at
the MP, PIP and DIP joints, and a sphere fixed in the hand frame where the
finger meets it when every joint flexes by ``--contact-deg``. Each time a
sample arrives (at most every ``--period-ms``) the finger is posed from the
glove's joint angles (the glove is the truth: the model is kinematic),
``mj_forward`` finds the contacts and their forces, and the torque those
contacts exert about each hinge (``qfrc_constraint``, N m) is sent as that
joint's ``torque`` command (N mm, resisting flexion), which exoglove turns
into a tendon force through the joint's calibrated linkage. Joints without
contact get a brake release (zero force, and it keeps the claim alive). On
exit (``--duration``, ``--until-contacts``, Ctrl-C, SIGTERM) it releases the
glove::

    exoglove run --device sim --force-feedback --udp-out 127.0.0.1:9001 --haptics-in 127.0.0.1:9010
    python3 exoglove_mujoco.py --stream-port 9001 --haptics 127.0.0.1:9010 --token TOKEN

The token: ``--token``, ``--run-file`` (``run-PORT.json``) or
``EXOGLOVE_TOKEN``, as for ``exoglove_wall.py`` (whose ``Haptics`` client
this reuses). At the end it prints one JSON line: the phalanx lengths it
used (from ``hello``), poses computed, poses with contact, commands sent,
accepted and refused (with the reasons), the largest torque per joint, and
whether the release was accepted. Without the ``mujoco`` package it says so
and exits with status 3.
"""

import argparse
import json
import math
import os
import signal
import socket
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from exoglove_wall import Haptics, last_sample  # noqa: E402

JOINTS = ("mp", "pip", "dip")
# Capsule radii of the phalanges, mm (an adult index finger).
RADIUS_MM = {"mp": 9.0, "pip": 8.0, "dip": 7.0}
# Masses of the phalanges, kg: MuJoCo's soft contacts scale their force with
# the effective mass at the contact.
MASS_KG = {"mp": 0.025, "pip": 0.012, "dip": 0.008}


def parse_args(argv):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--stream-port", type=int, default=9001, help="UDP port exoglove's --udp-out sends to")
    p.add_argument("--haptics", default="127.0.0.1:9010", help="exoglove's --haptics-in address")
    p.add_argument("--token", default=os.environ.get("EXOGLOVE_TOKEN"), help="the run's token")
    p.add_argument("--run-file", help="read the token from this run file")
    p.add_argument("--finger", default="index", help="the finger to model")
    p.add_argument("--contact-deg", type=float, default=15.0,
                   help="the sphere touches the fingertip when every joint flexes this far")
    p.add_argument("--object-radius-mm", type=float, default=20.0)
    p.add_argument("--max-torque-nmm", type=float, default=300.0,
                   help="cap of each torque command, N mm (exoglove's own limits apply too)")
    p.add_argument("--period-ms", type=float, default=10.0, help="how often to send")
    p.add_argument("--ttl-ms", type=int, default=100, help="lease of each command")
    p.add_argument("--hello-timeout-s", type=float, default=10.0,
                   help="how long to wait for the stream's hello")
    p.add_argument("--duration", type=float, help="seconds, then release and exit")
    p.add_argument("--until-contacts", type=int,
                   help="release and exit once this many poses have touched the object")
    p.add_argument("--name", default="mujoco-finger")
    return p.parse_args(argv)


def phalanx_lengths_mm(hello, finger):
    """The finger's phalanx lengths (mm) from a ``hello``: (mp, pip, dip)."""
    lengths = hello.get("phalanx_mm", {}).get(finger, {})
    missing = [j for j in JOINTS if not isinstance(lengths.get(j), (int, float)) or lengths[j] <= 0]
    if missing:
        raise ValueError(f"hello has no phalanx length for {finger}.{', '.join(missing)} "
                         f"(phalanx_mm: {hello.get('phalanx_mm')})")
    return tuple(float(lengths[j]) for j in JOINTS)


def fingertip_mm(lengths_mm, thetas_rad):
    """Planar forward kinematics in the model's frame (x along the straight
    finger, z towards the back of the hand; flexion turns the finger to -z)."""
    x = z = a = 0.0
    for length, theta in zip(lengths_mm, thetas_rad):
        a += theta
        x += length * math.cos(a)
        z -= length * math.sin(a)
    return x, z, a


def finger_mjcf(lengths_mm, contact_deg, object_radius_mm):
    """The MJCF of the finger and its object, lengths in mm (MuJoCo in m)."""
    m = 1e-3
    theta = math.radians(contact_deg)
    x, z, a = fingertip_mm(lengths_mm, [theta] * 3)
    # The sphere sits ahead of the tip along its path (the tip moves along
    # -(sin a, cos a) as the finger flexes), touching the distal capsule.
    gap = object_radius_mm + RADIUS_MM["dip"]
    cx, cz = x - gap * math.sin(a), z - gap * math.cos(a)
    bodies = ""
    closing = ""
    pos = "0 0 0"
    for j, length in zip(JOINTS, lengths_mm):
        bodies += (
            f'<body name="{j}" pos="{pos}">'
            f'<joint name="{j}" type="hinge" axis="0 1 0" limited="false"/>'
            f'<geom name="{j}" type="capsule" fromto="0 0 0 {length * m} 0 0" '
            f'size="{RADIUS_MM[j] * m}" mass="{MASS_KG[j]}" contype="1" conaffinity="0"/>'
        )
        closing += "</body>"
        pos = f"{length * m} 0 0"
    return (
        '<mujoco model="exoglove-finger">'
        '<option gravity="0 0 0" timestep="0.001"/>'
        '<default><geom solref="0.004 1" solimp="0.95 0.99 0.001"/></default>'
        "<worldbody>"
        f'<geom name="object" type="sphere" pos="{cx * m} 0 {cz * m}" '
        f'size="{object_radius_mm * m}" contype="0" conaffinity="1"/>'
        f"{bodies}{closing}"
        "</worldbody></mujoco>"
    )


class Finger:
    """The MuJoCo model and data of one finger."""

    def __init__(self, mujoco, lengths_mm, contact_deg, object_radius_mm):
        self.mj = mujoco
        self.model = mujoco.MjModel.from_xml_string(finger_mjcf(lengths_mm, contact_deg, object_radius_mm))
        self.data = mujoco.MjData(self.model)
        self.dof = [self.model.joint(j).dofadr[0] for j in JOINTS]

    def resisting_torques_nmm(self, thetas_rad):
        """Poses the finger, runs ``mj_forward``; per joint the torque (N mm)
        the contacts exert against flexion (0 where they do not), and the
        number of contacts."""
        d = self.data
        for dof, theta in zip(self.dof, thetas_rad):
            d.qpos[dof] = theta
        d.qvel[:] = 0.0
        self.mj.mj_forward(self.model, d)
        # Flexion is +theta about +y; a contact that pushes the finger open
        # exerts a negative generalised force on the hinge.
        return [max(0.0, -d.qfrc_constraint[dof] * 1e3) for dof in self.dof], int(d.ncon)


def main(argv=None):
    args = parse_args(argv if argv is not None else sys.argv[1:])
    try:
        import mujoco

        mujoco.MjModel  # a partial install imports but has no model
    except (ImportError, AttributeError) as e:
        print(f"exoglove_mujoco.py: needs the mujoco package (pip install mujoco): {e}", file=sys.stderr)
        return 3
    token = args.token
    if args.run_file:
        with open(args.run_file) as f:
            token = json.load(f)["token"]
    if not token:
        print("exoglove_mujoco.py: no token (--token, --run-file or EXOGLOVE_TOKEN)", file=sys.stderr)
        return 2
    stream = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    stream.bind(("127.0.0.1", args.stream_port))
    stream.settimeout(0.1)
    stop = {"now": False}

    def on_signal(_sig, _frame):
        stop["now"] = True

    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)

    # The hello (at start, and about once a second) carries the phalanx lengths.
    lengths = None
    deadline = time.monotonic() + args.hello_timeout_s
    while lengths is None and not stop["now"]:
        if time.monotonic() > deadline:
            print(f"exoglove_mujoco.py: no hello on udp port {args.stream_port} within "
                  f"{args.hello_timeout_s} s (is exoglove run --udp-out sending here?)", file=sys.stderr)
            return 1
        try:
            data = stream.recv(65536)
        except socket.timeout:
            continue
        for line in data.decode("utf-8", "replace").splitlines():
            try:
                m = json.loads(line)
            except ValueError:
                continue
            if m.get("type") == "hello":
                try:
                    lengths = phalanx_lengths_mm(m, args.finger)
                except ValueError as e:
                    print(f"exoglove_mujoco.py: {e}", file=sys.stderr)
                    return 1
    if lengths is None:
        return 1
    finger = Finger(mujoco, lengths, args.contact_deg, args.object_radius_mm)
    names = [f"{args.finger}.{j}" for j in JOINTS]

    h = Haptics(args.haptics, token)
    claimed = False
    claim_id = None
    last_send = 0.0
    poses = contact_poses = 0
    peak = {n: 0.0 for n in names}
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
                elif a.get("code") == "not_holder":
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
            joints = sample.get("joints", {})
            if not all(joints.get(n, {}).get("ok") for n in names):
                continue
            torques, ncon = finger.resisting_torques_nmm([joints[n]["theta_rad"] for n in names])
            poses += 1
            contact_poses += ncon > 0
            if args.until_contacts is not None and contact_poses >= args.until_contacts:
                stop["now"] = True
            for n, t in zip(names, torques):
                t = min(t, args.max_torque_nmm)
                if t > 0.0:
                    peak[n] = max(peak[n], t)
                    h.send({"op": "torque", "joint": n, "torque_nmm": round(float(t), 3), "ttl_ms": args.ttl_ms})
                else:
                    h.send({"op": "brake", "joint": n, "lock": False, "ttl_ms": args.ttl_ms})
    finally:
        rid = h.send({"op": "release"})
        a = h.wait(rid)
        print(json.dumps({
            "phalanx_mm": dict(zip(JOINTS, lengths)),
            "poses": poses,
            "contact_poses": contact_poses,
            "sent": h.sent,
            "accepted": h.accepted,
            "refused": h.refused,
            "refusals": h.reasons,
            "peak_torque_nmm": peak,
            "released": bool(a and a.get("ok")),
        }))
    return 0


if __name__ == "__main__":
    sys.exit(main())
