"""The MuJoCo example (examples/mujoco_drape.py) for a bounded number of steps, against a real
daemon."""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "examples"))

import mujoco_drape  # noqa: E402

from conftest import Daemon  # noqa: E402


def test_without_untangle_the_dropped_cloth_tangles_and_stays_tangled(daemon: Daemon) -> None:
    history = mujoco_drape.run(daemon.session, 1200, untangle=False, quiet=True)
    pairs = [p for _, p in history]
    assert pairs[0] == 0, "the cloth starts flat and untangled"
    assert max(pairs) > 0, "the drop never tangled the cloth: the scene does not test anything"
    assert all(p > 0 for p in pairs[-200:]), "the baseline untangled by itself"


def test_with_untangle_the_intersections_go_down_to_zero(daemon: Daemon) -> None:
    history = mujoco_drape.run(daemon.session, 2000, untangle=True, quiet=True)
    pairs = [p for _, p in history]
    assert max(pairs) > 0, "the drop never tangled the cloth: the scene does not test anything"
    assert all(p == 0 for p in pairs[-100:]), f"last pairs: {pairs[-10:]}"


def test_the_flex_mesh_and_force_coupling() -> None:
    import mujoco
    import numpy as np

    model = mujoco_drape.build_model(n=6)
    data = mujoco.MjData(model)
    cloth = mujoco_drape.FlexCloth(model, data)
    assert cloth.triangles.shape == (2 * 5 * 5, 3) and cloth.uv.shape == (36, 2)
    # Counter-clockwise in uv, every one.
    a, b, c = (cloth.uv[cloth.triangles[:, k]] for k in range(3))
    cross = (b - a)[:, 0] * (c - a)[:, 1] - (b - a)[:, 1] * (c - a)[:, 0]
    assert (cross > 0).all()
    # The positions are the flex vertices; a force on one vertex body moves that vertex.
    before = cloth.positions().copy()
    forces = np.zeros((36, 3), dtype=np.float32)
    forces[7] = [0.0, 0.0, 1.0]  # far more than its weight
    cloth.apply_forces(forces)
    np.testing.assert_array_equal(data.xfrc_applied[cloth.bodies[7], :3], forces[7])
    for _ in range(20):
        mujoco.mj_step(model, data)
    moved = cloth.positions() - before
    assert moved[7, 2] > 0 > moved[20, 2], "the pushed vertex rises while the others fall"
