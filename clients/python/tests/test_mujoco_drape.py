"""The MuJoCo example (examples/mujoco_drape.py) for a bounded number of steps, against a real
daemon: the cloth declares its masses and time step, and the forces are applied as sent."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import List

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "examples"))

import mujoco_drape  # noqa: E402

from conftest import Daemon  # noqa: E402

SWITCH = mujoco_drape.SELFCOLLIDE_STEP


def pairs_of(history: List[mujoco_drape.Frame]) -> List[int]:
    assert all(f.units == "physical" for f in history), "the example declares masses and dt"
    return [f.pairs for f in history]


def test_without_untangle_the_dropped_cloth_tangles_and_stays_tangled(daemon: Daemon) -> None:
    pairs = pairs_of(mujoco_drape.run(daemon.session, 1200, untangle=False, quiet=True))
    assert pairs[0] == 0, "the cloth starts flat and untangled"
    assert max(pairs) > 0, "the drop never tangled the cloth: the scene does not test anything"
    assert all(p > 0 for p in pairs[-200:]), "the baseline untangled by itself"


def test_with_mujoco_self_collision_after_the_tangle_the_baseline_stays_tangled(daemon: Daemon) -> None:
    history = mujoco_drape.run(daemon.session, 1200, untangle=False, selfcollide="after", quiet=True)
    pairs = pairs_of(history)
    assert not history[SWITCH - 1].self_collision and history[SWITCH].self_collision
    assert pairs[SWITCH] > 0, "the cloth was not tangled when self-collision came on"
    assert all(p > 0 for p in pairs[-200:]), "MuJoCo's self-collision untangled it by itself"


@pytest.mark.parametrize("mass", [0.3, 0.03], ids=["0.75g-vertices", "0.075g-vertices"])
def test_without_any_self_collision_the_daemon_keeps_the_cloth_untangled(
    daemon: Daemon, mass: float
) -> None:
    # With no self-collision at all the cloth keeps passing through itself as it slides on the
    # ball (the baseline). The example declares self_contact="daemon": the daemon also keeps the
    # layers apart, so the cloth ends untangled and stays so over the last 500 steps.
    model = mujoco_drape.build_model(mass=mass)
    pairs = pairs_of(mujoco_drape.run(daemon.session, 2000, untangle=True, quiet=True, model=model))
    base = pairs_of(
        mujoco_drape.run(
            daemon.session, 2000, untangle=False, quiet=True, model=mujoco_drape.build_model(mass=mass)
        )
    )
    assert sum(p > 0 for p in base[-500:]) > 250, "the baseline does not tangle: nothing is tested"
    assert all(p == 0 for p in pairs[-500:]), f"tangled steps of the last 500: {pairs[-500:]}"


def test_with_untangle_and_mujoco_self_collision_after_the_tangle_it_goes_down_to_zero(
    daemon: Daemon,
) -> None:
    history = mujoco_drape.run(daemon.session, 2000, untangle=True, selfcollide="after", quiet=True)
    pairs = pairs_of(history)
    assert max(pairs[:SWITCH]) > 0, "the drop never tangled the cloth: the scene does not test anything"
    assert history[-1].self_collision
    assert all(p == 0 for p in pairs[-100:]), f"last pairs: {pairs[-10:]}"


def test_with_untangle_and_mujoco_self_collision_from_the_first_tangle_it_goes_down_to_zero(
    daemon: Daemon,
) -> None:
    history = mujoco_drape.run(
        daemon.session, 2000, untangle=True, selfcollide="after", selfcollide_step=None, quiet=True
    )
    pairs = pairs_of(history)
    switch = next(f.step for f in history if f.self_collision)
    assert pairs[switch] > 0 and not any(pairs[:switch])
    # The daemon flagged vertices while MuJoCo's self-collision was on: their contacts were dropped.
    assert any(f.ccd_off for f in history[switch:])
    assert all(p == 0 for p in pairs[-100:]), f"last pairs: {pairs[-10:]}"


def test_the_flex_mesh_masses_and_force_coupling() -> None:
    import mujoco
    import numpy as np

    model = mujoco_drape.build_model(n=6, mass=0.072)
    data = mujoco.MjData(model)
    cloth = mujoco_drape.FlexCloth(model, data)
    assert cloth.triangles.shape == (2 * 5 * 5, 3) and cloth.uv.shape == (36, 2)
    # Counter-clockwise in uv, every one.
    a, b, c = (cloth.uv[cloth.triangles[:, k]] for k in range(3))
    cross = (b - a)[:, 0] * (c - a)[:, 1] - (b - a)[:, 1] * (c - a)[:, 0]
    assert (cross > 0).all()
    # The masses declared are the vertex bodies' (the cloth's mass shared by its 36 vertices).
    np.testing.assert_allclose(cloth.masses, model.body_mass[model.flex_vertbodyid])
    np.testing.assert_allclose(cloth.masses, 0.072 / 36)
    assert cloth.thickness == pytest.approx(2 * 0.004)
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


def test_flagged_vertices_lose_their_cloth_cloth_contacts_and_nothing_else() -> None:
    import mujoco
    import numpy as np

    def simulate(self_collision: bool, flagged, steps: int = 400):
        model = mujoco_drape.build_model()
        data = mujoco.MjData(model)
        cloth = mujoco_drape.FlexCloth(model, data)
        cloth.self_collision = self_collision
        for _ in range(steps):
            cloth.step(flagged)
        return cloth

    off = simulate(False, None)
    on = simulate(True, None)
    v = off.vnum
    assert np.abs(on.positions() - off.positions()).max() > 1e-3, "no self-contact in 400 steps"
    # Every vertex flagged: exactly as with self-collision off (floor and ball contacts stay).
    all_flagged = simulate(True, np.ones(v, dtype=bool))
    np.testing.assert_allclose(all_flagged.positions(), off.positions(), atol=1e-9)
    # Half flagged: the contacts touching a flagged vertex carry no force, the others do.
    cloth = on
    flagged = np.zeros(v, dtype=bool)
    flagged[: v // 2] = True
    model, data = cloth.model, cloth.data
    mujoco.mj_step1(model, data)
    rows = cloth.self_contact_rows(flagged)
    n = data.ncon
    own = np.flatnonzero((data.contact.flex[:n, 0] == 0) & (data.contact.flex[:n, 1] == 0))
    assert len(own) > 0
    dropped = set(rows.tolist())
    for i in own:
        e0, e1 = data.contact.elem[i]
        touches = bool(flagged[cloth.elements[e0]].any() or flagged[cloth.elements[e1]].any())
        contact_rows = set(range(data.contact.efc_address[i], data.contact.efc_address[i] + 4))
        assert (contact_rows <= dropped) == touches and (touches or not contact_rows & dropped)
    # Contacts with the ball and the floor are never dropped.
    others = [i for i in range(n) if i not in set(own.tolist()) and data.contact.efc_address[i] >= 0]
    assert others, "no contact with the ball or the floor in 400 steps"
    for i in others:
        assert data.contact.efc_address[i] not in dropped
