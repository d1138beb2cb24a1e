"""Shared fixtures: the repository, the real CLI binary, free loopback ports
and a running ``exoglove run --device sim`` that stops by itself."""

from __future__ import annotations

import os
import socket
import subprocess
import sys
import time
from pathlib import Path
from typing import Iterator, List

import pytest

REPO = Path(__file__).resolve().parents[4]


def exoglove_bin() -> Path:
    """The CLI: $EXOGLOVE_BIN, else target/debug/exoglove (cargo build -p exoglove-cli)."""
    env = os.environ.get("EXOGLOVE_BIN")
    path = Path(env) if env else REPO / "target" / "debug" / "exoglove"
    if not path.exists():
        pytest.fail(f"the exoglove CLI is not built at {path} (cargo build -p exoglove-cli, or set EXOGLOVE_BIN)")
    return path


@pytest.fixture(scope="session")
def exoglove() -> Path:
    return exoglove_bin()


@pytest.fixture(scope="session")
def examples() -> Path:
    return REPO / "examples" / "calibration"


def free_tcp_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Run:
    """``exoglove run --device sim ...`` in the background, killed at teardown."""

    def __init__(self, args: List[str], log: Path) -> None:
        self.log = log
        self._f = open(log, "w")
        self.proc = subprocess.Popen([str(exoglove_bin()), "run", "--device", "sim", *args],
                                     stdout=self._f, stderr=subprocess.STDOUT)

    def wait(self, timeout_s: float) -> int:
        return self.proc.wait(timeout=timeout_s)

    def stop(self) -> None:
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        self._f.close()

    def output(self) -> str:
        self._f.flush()
        return self.log.read_text(errors="replace")


@pytest.fixture
def sim_run(tmp_path: Path) -> Iterator:
    runs: List[Run] = []

    def start(*args: str) -> Run:
        r = Run(list(args), tmp_path / f"run{len(runs)}.log")
        runs.append(r)
        return r

    yield start
    for r in runs:
        r.stop()
