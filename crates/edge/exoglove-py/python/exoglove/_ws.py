"""A minimal WebSocket client (RFC 6455) over the standard library: enough
to read the text messages of ``exoglove run``'s ``/ws`` on loopback."""

from __future__ import annotations

import base64
import hashlib
import os
import socket
import struct
from typing import Optional, Tuple
from urllib.parse import urlsplit

_GUID = b"258EAFA5-E914-47DA-95CA-C5AB0DC85B11"
#: The largest message accepted, bytes (a sample is about 1 KiB).
MAX_MESSAGE_BYTES = 1 << 20


class WebSocketError(ConnectionError):
    """The server refused the handshake or broke the protocol."""


def _parse(url: str) -> Tuple[str, int, str]:
    u = urlsplit(url)
    if u.scheme != "ws":
        raise ValueError(f"websocket url {url!r}: only ws:// is supported")
    if not u.hostname:
        raise ValueError(f"websocket url {url!r} has no host")
    path = u.path or "/"
    if u.query:
        path += "?" + u.query
    return u.hostname, u.port or 80, path


class WebSocket:
    """A connected client; :meth:`recv` returns each text message."""

    def __init__(self, url: str, timeout_s: float = 10.0, rcvbuf_bytes: Optional[int] = None) -> None:
        host, port, path = _parse(url)
        family, kind, proto, _, addr = socket.getaddrinfo(host, port, type=socket.SOCK_STREAM)[0]
        self._sock = socket.socket(family, kind, proto)
        if rcvbuf_bytes:
            from .stream import large_receive_buffer

            large_receive_buffer(self._sock, rcvbuf_bytes)  # before connect: it sets the TCP window
        self._sock.settimeout(timeout_s)
        try:
            self._sock.connect(addr)
        except OSError:
            self._sock.close()
            raise
        key = base64.b64encode(os.urandom(16)).decode()
        request = (
            f"GET {path} HTTP/1.1\r\nHost: {host}:{port}\r\nUpgrade: websocket\r\n"
            f"Connection: Upgrade\r\nSec-WebSocket-Key: {key}\r\nSec-WebSocket-Version: 13\r\n\r\n"
        )
        self._sock.sendall(request.encode())
        self._buf = b""
        self._parts: list = []
        head = self._read_until(b"\r\n\r\n", 16384)
        status = head.split(b"\r\n", 1)[0].decode("latin-1")
        if " 101 " not in status + " ":
            body = self._buf[:500].decode("utf-8", "replace")
            raise WebSocketError(f"{url}: handshake refused: {status} {body}".strip())
        accept = base64.b64encode(hashlib.sha1(key.encode() + _GUID).digest())
        if accept not in head:
            raise WebSocketError(f"{url}: handshake: wrong Sec-WebSocket-Accept")
        self._sock.settimeout(None)

    def settimeout(self, timeout_s: Optional[float]) -> None:
        self._sock.settimeout(timeout_s)

    def _fill(self) -> None:
        chunk = self._sock.recv(65536)
        if not chunk:
            raise EOFError("websocket closed by the server")
        self._buf += chunk

    def _read_until(self, marker: bytes, limit: int) -> bytes:
        while marker not in self._buf:
            if len(self._buf) > limit:
                raise WebSocketError("handshake response too long")
            self._fill()
        head, self._buf = self._buf.split(marker, 1)
        return head

    def _send(self, opcode: int, payload: bytes) -> None:
        mask = os.urandom(4)
        n = len(payload)
        if n < 126:
            header = struct.pack("!BB", 0x80 | opcode, 0x80 | n)
        elif n < 1 << 16:
            header = struct.pack("!BBH", 0x80 | opcode, 0x80 | 126, n)
        else:
            header = struct.pack("!BBQ", 0x80 | opcode, 0x80 | 127, n)
        masked = bytes(b ^ mask[i % 4] for i, b in enumerate(payload))
        self._sock.sendall(header + mask + masked)

    def _frame(self) -> Optional[Tuple[int, bool, bytes]]:
        """The first whole frame of the buffer, consumed, or ``None`` (nothing
        consumed) while it is incomplete: a receive timeout never loses bytes."""
        buf = self._buf
        if len(buf) < 2:
            return None
        b0, b1 = buf[0], buf[1]
        n = b1 & 0x7F
        at = 2
        if n == 126:
            if len(buf) < 4:
                return None
            (n,) = struct.unpack("!H", buf[2:4])
            at = 4
        elif n == 127:
            if len(buf) < 10:
                return None
            (n,) = struct.unpack("!Q", buf[2:10])
            at = 10
        if n > MAX_MESSAGE_BYTES:
            raise WebSocketError(f"frame over {MAX_MESSAGE_BYTES} bytes")
        mask = None
        if b1 & 0x80:
            if len(buf) < at + 4:
                return None
            mask = buf[at : at + 4]
            at += 4
        if len(buf) < at + n:
            return None
        payload = buf[at : at + n]
        self._buf = buf[at + n :]
        if mask:
            payload = bytes(b ^ mask[i % 4] for i, b in enumerate(payload))
        return b0 & 0x0F, bool(b0 & 0x80), payload

    def recv(self) -> str:
        """The next text message; answers pings; ``EOFError`` at close.
        A ``socket.timeout`` leaves the connection usable."""
        while True:
            frame = self._frame()
            if frame is None:
                self._fill()
                continue
            opcode, fin, payload = frame
            if opcode == 0x9:
                self._send(0xA, payload)
            elif opcode == 0x8:
                try:
                    self._send(0x8, payload[:2])
                except OSError:
                    pass
                raise EOFError("websocket closed by the server")
            elif opcode in (0x0, 0x1, 0x2):
                self._parts.append(payload)
                if sum(len(p) for p in self._parts) > MAX_MESSAGE_BYTES:
                    raise WebSocketError(f"message over {MAX_MESSAGE_BYTES} bytes")
                if fin:
                    message = b"".join(self._parts)
                    self._parts = []
                    return message.decode("utf-8")

    def close(self) -> None:
        try:
            self._send(0x8, struct.pack("!H", 1000))
        except OSError:
            pass
        self._sock.close()
