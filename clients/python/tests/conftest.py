"""Fixtures: a real `untangle serve` process per test, on a session of its own.

The daemon binary is ``$UNTANGLE_BIN`` when set, else ``<target>/release/untangle`` where
``<target>`` is ``$CARGO_TARGET_DIR`` or the repository's ``target`` (build it first:
``cargo build --release``; ``scripts/test_clients.sh`` does).
"""

from __future__ import annotations

import itertools
import os
import signal
import subprocess
import time
from pathlib import Path
from typing import Iterator, List, Optional

import pytest

import untangle_client as uc

REPO = Path(__file__).resolve().parents[3]
_counter = itertools.count()


def daemon_binary() -> Path:
    """The `untangle` binary the tests run."""
    env = os.environ.get("UNTANGLE_BIN")
    if env:
        return Path(env)
    target = Path(os.environ.get("CARGO_TARGET_DIR", REPO / "target"))
    return target / "release" / "untangle"


def unique_session(tag: str) -> str:
    """A session name no other test (or test run) uses."""
    return f"py-{os.getpid()}-{next(_counter)}-{tag}"[:64]


class Daemon:
    """An `untangle serve --session NAME` process; `stop()` sends SIGTERM and waits."""

    def __init__(self, session: str, extra_args: Optional[List[str]] = None) -> None:
        self.session = session
        self.extra_args = extra_args or []
        self.proc: Optional[subprocess.Popen] = None

    def start(self, ready_timeout: float = 20.0) -> "Daemon":
        """Starts the daemon and waits until a client can open the session's services."""
        binary = daemon_binary()
        if not binary.exists():
            pytest.fail(f"daemon binary {binary} not found: run `cargo build --release` first")
        self.proc = subprocess.Popen(
            [str(binary), "serve", "--session", self.session, *self.extra_args],
            stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.PIPE,
            env={**os.environ, "RUST_LOG": "warn"},
        )
        deadline = time.monotonic() + ready_timeout
        while True:
            if self.proc.poll() is not None:
                err = self.proc.stderr.read().decode(errors="replace") if self.proc.stderr else ""
                pytest.fail(f"`untangle serve` exited with {self.proc.returncode}: {err}")
            try:
                uc.Client(session=self.session, timeout=0.2).close()
                return self
            except TimeoutError:
                if time.monotonic() > deadline:
                    self.stop()
                    pytest.fail("`untangle serve` did not open its services in time")

    def stop(self) -> Optional[int]:
        """SIGTERM, then wait (kill after 10 s). Returns the exit code."""
        if self.proc is None:
            return None
        proc, self.proc = self.proc, None
        if proc.poll() is None:
            proc.send_signal(signal.SIGTERM)
            try:
                proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()
        if proc.stderr:
            proc.stderr.close()
        return proc.returncode


@pytest.fixture
def session(request: pytest.FixtureRequest) -> str:
    """A fresh session name."""
    return unique_session(request.node.name.replace("[", "-").replace("]", "")[:24])


@pytest.fixture
def daemon(session: str) -> Iterator[Daemon]:
    """A running daemon on a fresh session, stopped after the test."""
    d = Daemon(session).start()
    try:
        yield d
    finally:
        d.stop()
