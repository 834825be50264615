"""Issue 6, point 3, for the Python client: the daemon killed with SIGKILL mid-stream.

The client must get a ``TimeoutError`` within its timeout (never a hang), and after a new daemon
starts on the same session it resumes by sending its mesh again; its next frames are answered.
"""

from __future__ import annotations

import threading
import time

import untangle_client as uc
from conftest import Daemon
from meshes import flat, grid


def test_a_sigkilled_daemon_is_a_timeout_and_the_client_resumes_on_a_restarted_one(
    session: str,
) -> None:
    tri, uv = grid(6)
    timeout = 0.5
    first = Daemon(session).start()
    assert first.proc is not None
    proc = first.proc
    c = uc.Client(session=session, timeout=timeout)
    try:
        c.set_mesh(tri, uv)
        # SIGKILL the daemon from another thread while the client steps as fast as it can.
        killer = threading.Timer(0.3, proc.kill)
        killer.start()
        answered = 0
        frame = 0
        failure = None
        while failure is None:
            frame += 1
            assert frame < 10_000_000, "the daemon was never killed"
            t0 = time.monotonic()
            try:
                r = c.step(flat(uv, 0.001 * (frame % 100)), frame=frame)
            except TimeoutError as e:
                failure = (e, time.monotonic() - t0)
                break
            assert r.status == "ok", r.reason
            answered += 1
        killer.join()
        proc.wait(timeout=10)
        assert proc.returncode == -9
        first.proc = None
        assert answered > 0, "no frame answered before the kill"
        err, took = failure
        assert "no answer from the daemon" in str(err), str(err)
        assert took < timeout + 1.0, f"the failed step took {took:.2f} s"
        assert not c.connected  # the ports are let go, so a new daemon can create the session

        # Without a daemon, the next call is a timeout too (bounded), not a hang.
        t0 = time.monotonic()
        try:
            c.set_mesh(tri, uv)
            raise AssertionError("set_mesh succeeded with no daemon")
        except TimeoutError:
            pass
        assert time.monotonic() - t0 < timeout + 1.0

        second = Daemon(session).start()
        try:
            # The new daemon knows nothing of the old mesh: send it again, then carry on.
            c.set_mesh(tri, uv)
            for i in range(1, 21):
                r = c.step(flat(uv, 0.01 * i), frame=frame + i)
                assert r.status == "ok", r.reason
                assert r.frame == frame + i
            stats = c.stats()
            assert stats["meshes_in"] == 1 and stats["answered"] == 20 and stats["bad"] == 0
            c.close()
        finally:
            assert second.stop() == 0
    finally:
        c.close()
        first.stop()
