"""The Python client against a real `untangle serve` process."""

from __future__ import annotations

import time

import numpy as np
import pytest

import untangle_client as uc
from conftest import Daemon, unique_session
from meshes import crossing_sheets, flat, grid


def test_valid_frames_get_one_answer_each(daemon: Daemon) -> None:
    tri, uv = grid(8)
    with uc.Client(session=daemon.session, timeout=5.0) as c:
        c.set_mesh(tri, uv)
        assert c.vertex_count == len(uv)
        for i in range(5):
            pos = flat(uv, z=0.01 * i)
            r = c.step(pos, frame=100 + i)
            assert r.status == "ok", r.reason
            assert r.ok and r.frame == 100 + i and r.generation == c.generation
            assert r.forces.shape == (len(uv), 3) and r.forces.dtype == np.float32
            assert r.velocities.shape == (len(uv), 3) and r.velocities.dtype == np.float32
            assert r.displacements.shape == (len(uv), 3) and r.displacements.dtype == np.float32
            assert r.flags.shape == (len(uv),) and r.flags.dtype == np.uint32
            assert r.report["intersecting_pairs"] == 0
            assert r.report["units"] == "response" and r.report["dt"] == 0.0
            for key in (
                "tracked_paths",
                "shrinking_paths",
                "stalled_paths",
                "oldest_path_frames",
                "settling_vertices",
            ):
                assert r.report[key] == 0, key
            assert r.report["max_step"] == 0.0
            assert set(r.report["path_counts"]) == {"CLOSED", "LL", "BLI", "BLB", "BB", "BI", "II"}
            assert r.report["timings_ms"]["daemon_total"] >= 0.0
            assert not r.flags.any()
        stats = c.stats()
        assert stats["frames_in"] == 5 and stats["answered"] == 5 and stats["meshes_in"] == 1


def test_frame_numbers_default_to_counting_up(daemon: Daemon) -> None:
    tri, uv = grid(4)
    with uc.Client(session=daemon.session, timeout=5.0) as c:
        c.set_mesh(tri, uv)
        assert [c.step(flat(uv)).frame for _ in range(3)] == [0, 1, 2]


def test_a_tangled_frame_reports_its_intersections(daemon: Daemon) -> None:
    tri, uv, pos = crossing_sheets()
    with uc.Client(session=daemon.session, timeout=5.0) as c:
        c.set_mesh(tri, uv)
        r = c.step(pos, frame=1)
        assert r.status == "ok", r.reason
        assert r.report["intersecting_pairs"] > 0
        assert r.report["segments"] >= r.report["intersecting_pairs"]
        assert sum(r.report["path_counts"].values()) >= 1
        # Moved apart: no intersection left.
        apart = pos.copy()
        apart[len(pos) // 2 :, 2] += 2.0
        assert c.step(apart, frame=2).report["intersecting_pairs"] == 0


@pytest.mark.parametrize(
    "convert",
    [
        lambda p: p.astype(np.float64),
        lambda p: p.astype(np.float32),
        lambda p: np.asfortranarray(p),
        lambda p: p.tolist(),
        lambda p: np.round(p * 10).astype(np.int32),
        lambda p: np.repeat(p, 2, axis=0)[::2],  # a strided view
    ],
    ids=["f64", "f32", "fortran", "list", "int32", "strided"],
)
def test_positions_of_any_real_dtype_and_layout_are_converted(daemon: Daemon, convert) -> None:
    tri, uv = grid(5)
    with uc.Client(session=daemon.session, timeout=5.0) as c:
        c.set_mesh(tri, uv)
        r = c.step(convert(flat(uv, 0.5)), frame=1)
        assert r.status == "ok", r.reason


@pytest.mark.parametrize(
    "bad",
    [
        lambda p: p[:, :2],
        lambda p: p[:-1],
        lambda p: np.concatenate([p, p[:1]]),
        lambda p: p[:, :, None],
        lambda p: p.ravel(),
        lambda p: p.astype(np.complex64),
        lambda p: p.astype(str),
        lambda p: p.astype(object),
        lambda p: p.astype(bool),
        lambda p: [[0.0, 1.0], [2.0]],
    ],
    ids=["two-columns", "too-few", "too-many", "3d", "flat", "complex", "str", "object", "bool", "ragged"],
)
def test_positions_of_wrong_shape_or_dtype_are_a_value_error(daemon: Daemon, bad) -> None:
    tri, uv = grid(5)
    with uc.Client(session=daemon.session, timeout=5.0) as c:
        c.set_mesh(tri, uv)
        with pytest.raises(ValueError):
            c.step(bad(flat(uv)), frame=1)
        # The connection is still good.
        assert c.step(flat(uv), frame=2).status == "ok"


def test_bad_meshes_are_a_value_error(daemon: Daemon) -> None:
    tri, uv = grid(4)
    with uc.Client(session=daemon.session, timeout=5.0) as c:
        for bad_tri, bad_uv in [
            (tri.astype(np.float64), uv),  # float indices
            (tri[:, :2], uv),  # two corners
            (tri - 20, uv),  # negative
            (tri, uv[:, :1]),  # one uv coordinate
            (tri, uv.astype(str)),
        ]:
            with pytest.raises(ValueError):
                c.set_mesh(bad_tri, bad_uv)
        # An index past the last vertex: the daemon says so.
        with pytest.raises(uc.MeshRejectedError) as e:
            c.set_mesh(tri + 1, uv)
        assert e.value.status == "index_out_of_range"
        assert isinstance(e.value, ValueError)
        # A triangle with a repeated corner is not a cloth mesh.
        with pytest.raises(uc.MeshRejectedError) as e:
            c.set_mesh(np.array([[0, 1, 1]]), np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]]))
        assert e.value.status == "invalid_mesh"
        # Per-vertex uvs must be one per vertex: a mismatched count is refused here.
        with pytest.raises(ValueError):
            c.set_mesh(tri, uv, vertex_count=len(uv) + 1)
        # The client is still usable.
        c.set_mesh(tri, uv)
        assert c.step(flat(uv), frame=0).status == "ok"


def test_non_finite_positions_get_an_error_status_and_zero_corrections(daemon: Daemon) -> None:
    tri, uv = grid(4)
    with uc.Client(session=daemon.session, timeout=5.0) as c:
        c.set_mesh(tri, uv)
        pos = flat(uv)
        pos[3, 1] = np.nan
        r = c.step(pos, frame=7)
        assert r.status == "non_finite" and not r.ok
        assert "3" in r.reason
        assert r.forces.shape == (len(uv), 3) and not r.forces.any()
        assert c.step(flat(uv), frame=8).status == "ok"


def test_step_before_any_mesh_is_an_error(daemon: Daemon) -> None:
    with uc.Client(session=daemon.session, timeout=5.0) as c:
        with pytest.raises(RuntimeError, match="set_mesh"):
            c.step(np.zeros((3, 3)), frame=0)


def test_no_daemon_is_a_timeout_error() -> None:
    start = time.monotonic()
    with pytest.raises(TimeoutError, match="no daemon serves session"):
        uc.Client(session=unique_session("nobody"), timeout=0.3)
    assert time.monotonic() - start < 3.0


def test_bad_session_name_is_a_value_error() -> None:
    for name in ["", "a/b", "x" * 65, "sp ace"]:
        with pytest.raises(ValueError):
            uc.Client(session=name, timeout=0.1)


def test_a_dead_daemon_is_a_timeout_and_set_mesh_resumes_after_a_restart(session: str) -> None:
    tri, uv = grid(6)
    first = Daemon(session).start()
    try:
        c = uc.Client(session=session, timeout=1.0)
        c.set_mesh(tri, uv)
        assert c.step(flat(uv), frame=1).status == "ok"
    finally:
        assert first.stop() == 0
    start = time.monotonic()
    with pytest.raises(TimeoutError):
        c.step(flat(uv), frame=2)
    assert time.monotonic() - start < 3.0
    assert not c.connected  # the ports are let go, so a new daemon can create the session

    second = Daemon(session).start()
    try:
        # The new daemon does not know the old mesh generation: it says so...
        r = c.step(flat(uv), frame=3)
        assert r.status == "unknown_generation"
        # ...and sending the mesh again resumes.
        c.set_mesh(tri, uv)
        for i in range(4, 7):
            assert c.step(flat(uv, 0.1 * i), frame=i).status == "ok"
        c.close()
    finally:
        assert second.stop() == 0


def test_results_stay_valid_after_later_steps(daemon: Daemon) -> None:
    tri, uv, pos = crossing_sheets()
    with uc.Client(session=daemon.session, timeout=5.0) as c:
        c.set_mesh(tri, uv)
        first = c.step(pos, frame=1)
        keep = (first.forces.copy(), first.flags.copy())
        for i in range(2, 6):
            c.step(pos, frame=i)
        np.testing.assert_array_equal(first.forces, keep[0])
        np.testing.assert_array_equal(first.flags, keep[1])


def test_per_corner_uvs_are_accepted(daemon: Daemon) -> None:
    tri, uv = grid(5)
    # A seam: every triangle gets its own three uv entries.
    table = uv[tri.reshape(-1)]
    corners = np.arange(3 * len(tri)).reshape(-1, 3)
    with uc.Client(session=daemon.session, timeout=5.0) as c:
        c.set_mesh(tri, table, uv_indices=corners, vertex_count=len(uv))
        assert c.vertex_count == len(uv)
        assert c.step(flat(uv), frame=0).status == "ok"
        with pytest.raises(ValueError, match="vertex_count"):
            c.set_mesh(tri, table, uv_indices=corners)


# -- masses, time step and thickness (physical units) ---------------------------------------


def test_without_masses_or_time_step_the_answer_is_in_response_units(daemon: Daemon) -> None:
    tri, uv, pos = crossing_sheets()
    with uc.Client(session=daemon.session, timeout=5.0) as c:
        for kwargs in ({}, {"dt": 0.002}, {"mass": 0.001}, {"thickness": 0.004}):
            c.set_mesh(tri, uv, **kwargs)
            r = c.step(pos)
            assert r.status == "ok", r.reason
            assert r.report["units"] == "response", kwargs
            assert r.report["dt"] == 0.0, kwargs
            assert not r.velocities.any(), kwargs
            assert r.report["intersecting_pairs"] > 0


@pytest.mark.parametrize("masses", ["uniform", "per-vertex"])
def test_masses_and_time_step_get_an_answer_in_physical_units(daemon: Daemon, masses: str) -> None:
    tri, uv, pos = crossing_sheets()
    v = len(uv)
    dt = 0.002
    m = np.full(v, 0.0025)
    if masses == "per-vertex":
        m[v // 2 :] = 0.001  # the upright sheet is lighter
    mass = 0.0025 if masses == "uniform" else m
    with uc.Client(session=daemon.session, timeout=5.0) as c:
        c.set_mesh(tri, uv, mass=mass, dt=dt, thickness=0.002)
        moved = False
        for frame in range(4):
            r = c.step(pos, frame=frame)
            assert r.status == "ok", r.reason
            assert r.report["units"] == "physical"
            assert r.report["dt"] == pytest.approx(dt, rel=1e-6)
            assert r.report["intersecting_pairs"] > 0
            assert 0.0 <= r.report["max_step"] <= 0.25 + 1e-4  # the default step bound
            # One correction in three forms: force = m v / dt, displacement = v dt.
            f = r.forces.astype(np.float64)
            vel = r.velocities.astype(np.float64)
            d = r.displacements.astype(np.float64)
            scale = max(float(np.abs(f).max()), 1e-30)
            np.testing.assert_allclose(f, m[:, None] * vel / dt, rtol=1e-4, atol=1e-5 * scale)
            np.testing.assert_allclose(d, vel * dt, rtol=1e-4, atol=1e-5 * max(float(np.abs(d).max()), 1e-30))
            # Momentum is conserved (no pinned vertex here).
            momentum = (m[:, None] * vel).sum(axis=0)
            assert np.abs(momentum).max() <= 1e-4 * max(float((m[:, None] * np.abs(vel)).sum()), 1e-30)
            moved |= bool(np.abs(vel).max() > 0)
        assert moved, "a tangled cloth with masses and a time step got no correction"


def test_a_frame_time_step_makes_the_answer_physical_and_is_echoed(daemon: Daemon) -> None:
    tri, uv, pos = crossing_sheets()
    with uc.Client(session=daemon.session, timeout=5.0) as c:
        c.set_mesh(tri, uv, mass=0.001)  # masses, no time step yet
        assert c.step(pos, frame=1).report["units"] == "response"
        r = c.step(pos, frame=2, dt=1 / 120)
        assert r.status == "ok", r.reason
        assert r.report["units"] == "physical"
        assert r.report["dt"] == pytest.approx(1 / 120, rel=1e-6)
        c.set_mesh(tri, uv, mass=0.001, dt=0.002)
        assert c.step(pos, frame=3).report["dt"] == pytest.approx(0.002, rel=1e-6)
        assert c.step(pos, frame=4, dt=0.0005).report["dt"] == pytest.approx(0.0005, rel=1e-6)
        assert c.step(pos, frame=5, dt=0).report["dt"] == pytest.approx(0.002, rel=1e-6)


def test_pinned_vertices_are_never_moved(daemon: Daemon) -> None:
    tri, uv, pos = crossing_sheets()
    v = len(uv)
    m = np.full(v, 0.001)
    m[: v // 2] = 0.0  # the flat sheet is pinned: the upright one takes every correction
    with uc.Client(session=daemon.session, timeout=5.0) as c:
        c.set_mesh(tri, uv, mass=m, dt=0.002)
        moved = False
        for frame in range(4):
            r = c.step(pos, frame=frame)
            assert r.status == "ok", r.reason
            assert r.report["units"] == "physical"
            for a in (r.forces, r.velocities, r.displacements):
                assert not a[: v // 2].any(), "a pinned vertex got a correction"
            moved |= bool(np.abs(r.velocities[v // 2 :]).max() > 0)
        assert moved, "the free sheet got no correction"


def test_the_daemon_rejects_an_absurd_time_step_with_bad_physics(daemon: Daemon) -> None:
    tri, uv = grid(4)
    with uc.Client(session=daemon.session, timeout=5.0) as c:
        with pytest.raises(uc.MeshRejectedError) as e:
            c.set_mesh(tri, uv, mass=0.001, dt=2.0)  # two seconds a step
        assert e.value.status == "bad_physics"
        c.set_mesh(tri, uv, mass=0.001, dt=0.002)
        r = c.step(flat(uv), frame=1, dt=5.0)
        assert r.status == "bad_physics" and not r.ok
        assert not r.forces.any() and not r.velocities.any() and not r.displacements.any()
        assert c.step(flat(uv), frame=2).status == "ok"


@pytest.mark.parametrize(
    "kwargs",
    [
        {"mass": -1.0},
        {"mass": 0.0},
        {"mass": float("nan")},
        {"mass": float("inf")},
        {"mass": 1e39},  # not a float32
        {"mass": True},
        {"mass": "1"},
        {"mass": "v-1"},  # one mass too few
        {"mass": "v+1"},
        {"mass": "2d"},
        {"mass": "negative-one"},
        {"mass": "nan-one"},
        {"mass": "all-zero"},
        {"mass": "complex"},
        {"dt": -0.002},
        {"dt": float("nan")},
        {"dt": float("inf")},
        {"dt": [0.002]},
        {"dt": "0.002"},
        {"thickness": -0.001},
        {"thickness": float("nan")},
        {"thickness": np.zeros(3)},
        {"self_contact": "both"},
        {"self_contact": "Daemon"},
        {"self_contact": 1},
        {"self_contact": None},
    ],
    ids=lambda k: "-".join(f"{a}={b}" for a, b in k.items()),
)
def test_bad_masses_time_steps_and_thicknesses_are_a_value_error(daemon: Daemon, kwargs) -> None:
    tri, uv = grid(4)
    v = len(uv)
    arrays = {
        "v-1": np.ones(v - 1),
        "v+1": np.ones(v + 1),
        "2d": np.ones((v, 1)),
        "negative-one": np.r_[np.ones(v - 1), -1.0],
        "nan-one": np.r_[np.ones(v - 1), np.nan],
        "all-zero": np.zeros(v),
        "complex": np.ones(v, dtype=np.complex64),
    }
    if isinstance(kwargs.get("mass"), str) and kwargs["mass"] in arrays:
        kwargs = {"mass": arrays[kwargs["mass"]]}
    with uc.Client(session=daemon.session, timeout=5.0) as c:
        with pytest.raises(ValueError) as e:
            c.set_mesh(tri, uv, **kwargs)
        assert not isinstance(e.value, uc.MeshRejectedError), "refused by the daemon, not the client"
        # Nothing was sent: the client is still usable.
        c.set_mesh(tri, uv, mass=np.r_[0.0, np.ones(v - 1)], dt=0.002, thickness=0.001)
        assert c.step(flat(uv), frame=0).status == "ok"


def test_self_contact_is_declared_and_kept_apart_reported(daemon: Daemon) -> None:
    tri, uv, pos = crossing_sheets()
    with uc.Client(session=daemon.session, timeout=5.0) as c:
        with pytest.raises(ValueError, match='"simulator" or "daemon"'):
            c.set_mesh(tri, uv, self_contact="none")
        for contact in ("simulator", "daemon"):
            c.set_mesh(tri, uv, mass=0.001, dt=0.002, self_contact=contact)
            for frame in range(3):
                r = c.step(pos, frame=frame)
                assert r.status == "ok", r.reason
                assert 0 <= r.report["kept_apart"] <= len(uv)
                if contact == "simulator":
                    assert r.report["kept_apart"] == 0


@pytest.mark.parametrize("dt", [-1.0, float("nan"), float("inf"), "0.1", [0.1], True])
def test_a_bad_frame_time_step_is_a_value_error(daemon: Daemon, dt) -> None:
    tri, uv = grid(4)
    with uc.Client(session=daemon.session, timeout=5.0) as c:
        c.set_mesh(tri, uv, mass=0.001, dt=0.002)
        with pytest.raises(ValueError, match="dt"):
            c.step(flat(uv), frame=1, dt=dt)
        assert c.step(flat(uv), frame=2, dt=0.001).status == "ok"
