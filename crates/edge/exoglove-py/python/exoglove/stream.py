"""A client of a running ``exoglove run``: its samples as they come, and the
last N seconds as numpy arrays.

Two transports, the messages of both being the live stream's JSON
(``{"type": "sample" | "hello" | "status", ...}``):

- UDP JSON lines: :meth:`Stream.udp` binds a loopback port; start
  ``exoglove run --udp-out 127.0.0.1:PORT`` with :attr:`Stream.port`. One
  datagram per sample; ``hello`` when the run starts streaming, with each
  ``status`` (about once a second), and on every reconnection and
  recalibration.
- WebSocket: :meth:`Stream.websocket` connects to ``ws://HOST:PORT/ws`` of
  ``exoglove run`` (its dashboard port); ``hello`` (the joints and their
  calibration) comes on connect and again on every recalibration. The
  server lets a client lag by about a second of samples before it skips
  some for that client: those show as gaps.

A background thread receives into a ring buffer of ``buffer_samples``
samples. Sequence gaps (samples the device sent that never arrived) are
counted in :attr:`Stream.gaps`, never hidden.
"""

from __future__ import annotations

import collections
import itertools
import json
import socket
import threading
import time
import warnings
from typing import Any, Deque, Dict, Iterator, List, Optional, Tuple

import numpy as np

from ._ws import WebSocket

#: The kernel receive buffer asked for (UDP and WebSocket), bytes: several
#: seconds of samples, so that a reader stalled by a busy machine catches up
#: instead of losing them.
RCVBUF_BYTES = 8 << 20
_SO_RCVBUFFORCE = getattr(socket, "SO_RCVBUFFORCE", 33)


def large_receive_buffer(sock: socket.socket, size: int = RCVBUF_BYTES) -> None:
    """Asks for a ``size``-byte receive buffer: beyond ``net.core.rmem_max``
    where permitted (``SO_RCVBUFFORCE``), else up to it."""
    try:
        sock.setsockopt(socket.SOL_SOCKET, _SO_RCVBUFFORCE, size)
        return
    except OSError:
        pass
    try:
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, size)
    except OSError:
        pass

Sample = Dict[str, Any]


class Stream:
    """Samples of a running ``exoglove run``; use :meth:`udp` or :meth:`websocket`."""

    def __init__(self, source: Any, describe: str, buffer_samples: int = 120_000) -> None:
        if buffer_samples < 1:
            raise ValueError(f"buffer_samples = {buffer_samples} must be at least 1")
        self._source = source
        self._describe = describe
        self._buffer: Deque[Tuple[int, Sample, float]] = collections.deque(maxlen=buffer_samples)
        self._count = 0  # samples received, the index of the next one
        self._cond = threading.Condition()
        self._closed = False
        self._error: Optional[BaseException] = None
        self.hello: Optional[Dict[str, Any]] = None
        """The latest ``hello`` (over either transport), or ``None``."""
        self.hellos: List[Tuple[float, Dict[str, Any]]] = []
        """Every ``hello`` with the local time it arrived (``time.time()``)."""
        self.status: Optional[Dict[str, Any]] = None
        """The latest ``status`` (WebSocket only), or ``None``."""
        self.gaps = 0
        """Sequence gaps seen so far (each gap may span several samples)."""
        self.lost = 0
        """Samples missing in those gaps."""
        self.malformed = 0
        """Messages that were not valid JSON of the stream's schema."""
        self._last_seq: Optional[int] = None
        self._thread = threading.Thread(target=self._run, name=f"exoglove-stream {describe}", daemon=True)
        self._thread.start()

    # ----- construction -------------------------------------------------
    @classmethod
    def udp(cls, port: int = 0, host: str = "127.0.0.1", buffer_samples: int = 120_000) -> "Stream":
        """Listens for ``exoglove run --udp-out HOST:PORT`` on ``host:port``
        (``port = 0``: a free port, see :attr:`port`)."""
        sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        large_receive_buffer(sock)
        sock.bind((host, port))
        sock.settimeout(0.2)
        return cls(("udp", sock), f"udp {host}:{sock.getsockname()[1]}", buffer_samples)

    @classmethod
    def websocket(
        cls,
        url: str = "ws://127.0.0.1:8080/ws",
        max_rate_hz: Optional[float] = None,
        buffer_samples: int = 120_000,
        timeout_s: float = 10.0,
    ) -> "Stream":
        """Connects to the WebSocket of ``exoglove run`` (``--port``, default
        8080). ``max_rate_hz`` asks the server to thin samples for this client."""
        if max_rate_hz is not None:
            url += ("&" if "?" in url else "?") + f"max_rate_hz={max_rate_hz:g}"
        ws = WebSocket(url, timeout_s=timeout_s, rcvbuf_bytes=RCVBUF_BYTES)
        ws.settimeout(0.2)
        return cls(("ws", ws), url, buffer_samples)

    @property
    def transport(self) -> str:
        """``"udp"`` or ``"ws"``."""
        return self._source[0]

    @property
    def port(self) -> int:
        """The UDP port listened on (for ``--udp-out``)."""
        kind, src = self._source
        if kind != "udp":
            raise ValueError(f"{self._describe} is not a UDP stream")
        return src.getsockname()[1]

    # ----- the receiving thread -----------------------------------------
    def _messages(self) -> Iterator[Optional[str]]:
        kind, src = self._source
        while not self._closed:
            try:
                if kind == "udp":
                    data = src.recv(65536)
                    for line in data.decode("utf-8", "replace").splitlines():
                        yield line
                else:
                    yield src.recv()
            except socket.timeout:
                yield None

    def _run(self) -> None:
        try:
            for text in self._messages():
                if text is None or not text.strip():
                    continue
                try:
                    msg = json.loads(text)
                    kind = msg["type"]
                except (ValueError, KeyError, TypeError):
                    self.malformed += 1
                    continue
                if kind == "sample":
                    self._add(msg)
                elif kind == "hello":
                    with self._cond:
                        self.hello = msg
                        self.hellos.append((time.time(), msg))
                        self._cond.notify_all()
                elif kind == "status":
                    self.status = msg
        except EOFError:
            pass
        except BaseException as e:  # reported to the reader, not lost
            if not self._closed:
                self._error = e
        finally:
            with self._cond:
                self._closed = True
                self._cond.notify_all()

    def _add(self, msg: Sample) -> None:
        arrival = time.monotonic()
        seq = msg.get("seq")
        if not isinstance(seq, int):
            self.malformed += 1
            return
        if self._last_seq is not None:
            step = (seq - self._last_seq) % (1 << 32)
            if step != 1 and step != 0:
                self.gaps += 1
                self.lost += step - 1 if step < (1 << 31) else 0
        self._last_seq = seq
        with self._cond:
            self._buffer.append((self._count, msg, arrival))
            self._count += 1
            self._cond.notify_all()

    # ----- reading --------------------------------------------------------
    @property
    def received(self) -> int:
        """Samples received so far."""
        return self._count

    def wait_for(self, n: int, timeout_s: float) -> bool:
        """Waits until ``n`` samples were received in all; ``False`` on timeout."""
        deadline = time.monotonic() + timeout_s
        with self._cond:
            while self._count < n:
                self._raise_error()
                left = deadline - time.monotonic()
                if left <= 0 or self._closed:
                    return self._count >= n
                self._cond.wait(left)
        return True

    def wait_for_hello(self, timeout_s: float) -> Optional[Dict[str, Any]]:
        """Waits for a ``hello``; returns it, or ``None`` on timeout."""
        deadline = time.monotonic() + timeout_s
        with self._cond:
            while self.hello is None and not self._closed:
                left = deadline - time.monotonic()
                if left <= 0:
                    break
                self._cond.wait(left)
            return self.hello

    def _raise_error(self) -> None:
        if self._error is not None:
            raise ConnectionError(f"{self._describe}: {self._error}") from self._error

    def samples(self, timeout_s: Optional[float] = None, with_arrival: bool = False) -> Iterator[Any]:
        """Yields every sample from now on, in order, as the stream's dict
        (with ``with_arrival``: ``(arrival_s, sample)``, ``arrival_s`` being
        ``time.monotonic()`` when the receiving thread got it).

        Stops when the stream is closed, or after ``timeout_s`` seconds
        without a sample. A reader slower than the stream for longer than the
        ring buffer holds loses the oldest samples; that is reported with a
        warning naming how many."""
        with self._cond:
            cursor = self._count
        while True:
            with self._cond:
                deadline = None if timeout_s is None else time.monotonic() + timeout_s
                while self._count <= cursor:
                    self._raise_error()
                    if self._closed:
                        return
                    left = None if deadline is None else deadline - time.monotonic()
                    if left is not None and left <= 0:
                        return
                    self._cond.wait(left if left is not None else 0.5)
                first = self._buffer[0][0]
                if cursor < first:
                    warnings.warn(f"{self._describe}: reader fell behind, {first - cursor} samples dropped from the buffer")
                    cursor = first
                # The newest samples, walked from the end: O(new samples).
                newest = itertools.islice(reversed(self._buffer), self._count - cursor)
                batch = [(t, m) if with_arrival else m for _, m, t in newest]
                batch.reverse()
                cursor = self._count
            yield from batch

    def __iter__(self) -> Iterator[Sample]:
        return self.samples()

    def last(self, seconds: float) -> Dict[str, np.ndarray]:
        """The samples of the last ``seconds`` of device time, as arrays.

        Keys: ``seq`` and ``device_time_us`` (uint64), ``time_s`` (device time
        relative to the newest sample, float64, <= 0), ``capture_ns``,
        ``publish_ns``, per joint ``<joint>.theta_rad``, ``<joint>.alpha_rad``
        (float64) and ``<joint>.ok`` (bool), and ``forces_n`` (2-D). Empty
        arrays when nothing was received."""
        if not (seconds > 0):
            raise ValueError(f"seconds = {seconds} must be > 0")
        with self._cond:
            msgs = [m for _, m, _ in self._buffer]
        if not msgs:
            return {"seq": np.zeros(0, np.uint64), "device_time_us": np.zeros(0, np.uint64), "time_s": np.zeros(0)}
        newest = msgs[-1]["device_time_us"]
        since = newest - seconds * 1e6
        k = len(msgs)
        while k > 0 and msgs[k - 1]["device_time_us"] > since:
            k -= 1
        msgs = msgs[k:]
        t_us = np.array([m["device_time_us"] for m in msgs], dtype=np.uint64)
        out: Dict[str, np.ndarray] = {
            "seq": np.array([m["seq"] for m in msgs], dtype=np.uint64),
            "device_time_us": t_us,
            "time_s": (t_us.astype(np.float64) - float(newest)) * 1e-6,
            "capture_ns": np.array([m.get("capture_ns", 0) for m in msgs], dtype=np.uint64),
            "publish_ns": np.array([m.get("publish_ns", 0) for m in msgs], dtype=np.uint64),
        }
        names = sorted(msgs[-1]["joints"])
        nan = {"theta_rad": float("nan"), "alpha_rad": float("nan"), "ok": False}
        for name in names:
            vals = [m["joints"].get(name, nan) for m in msgs]
            out[f"{name}.theta_rad"] = np.array([v["theta_rad"] for v in vals], dtype=np.float64)
            out[f"{name}.alpha_rad"] = np.array([v["alpha_rad"] for v in vals], dtype=np.float64)
            out[f"{name}.ok"] = np.array([v["ok"] for v in vals], dtype=bool)
        width = max(len(m.get("forces_n", [])) for m in msgs)
        forces = np.full((len(msgs), width), np.nan)
        for i, m in enumerate(msgs):
            f = m.get("forces_n", [])
            forces[i, : len(f)] = f
        out["forces_n"] = forces
        return out

    # ----- closing --------------------------------------------------------
    def close(self) -> None:
        """Stops receiving and closes the socket."""
        self._closed = True
        self._thread.join(timeout=2.0)
        kind, src = self._source
        src.close()

    def __enter__(self) -> "Stream":
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    def __repr__(self) -> str:
        return f"Stream({self._describe}, received={self._count}, gaps={self.gaps})"
