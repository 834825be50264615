"""The MuJoCo example (examples/mujoco_drape.py) for a bounded number of steps, against a real
daemon."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "examples"))

import mujoco_drape  # noqa: E402

from conftest import Daemon  # noqa: E402


def test_without_untangle_the_dropped_cloth_tangles_and_stays_tangled(daemon: Daemon) -> None:
    history = mujoco_drape.run(daemon.session, 1200, untangle=False, quiet=True)
    pairs = [p for _, p in history]
    assert pairs[0] == 0, "the cloth starts flat and untangled"
    assert max(pairs) > 0, "the drop never tangled the cloth: the scene does not test anything"
    assert all(p > 0 for p in pairs[-200:]), "the baseline untangled by itself"


@pytest.mark.xfail(
    strict=True,
    reason="not reached yet: on the serve branch the daemon's GiaProcessor returns zero forces "
    "(the response of issue 3 is not wired in); with the response branch merged and wired in, "
    "the forces lower the pairs in this scene but MuJoCo's selfcollide='none' cloth re-tangles "
    "(nothing keeps untangled layers apart), so the pairs do not stay at zero",
)
def test_with_untangle_the_intersections_go_down_to_zero(daemon: Daemon) -> None:
    history = mujoco_drape.run(daemon.session, 2500, untangle=True, quiet=True)
    pairs = [p for _, p in history]
    assert max(pairs) > 0, "the drop never tangled the cloth: the scene does not test anything"
    assert all(p == 0 for p in pairs[-100:]), f"last pairs: {pairs[-10:]}"
