#!/usr/bin/env python3
"""NVIDIA Newton's VBD cloth (PyPI ``newton`` 1.8.0, ``warp-lang`` 1.20.1, CPU) coupled to
``untangle serve``.

A grid cloth in SI units (metres, kilograms, seconds) is dropped onto a ball and a box
(``--scene ballbox``) or onto a ball (``--scene ball``) with VBD's self-contact off, so it falls
through itself and tangles. ``--self-contact after`` switches VBD's self-contact on at
``--switch-time`` seconds (both in the coupled run and in its baseline), ``off`` never does (and
declares ``self_contact="daemon"``: the daemon keeps the layers apart).

Coupling, per PROTOCOL.md *Units* (VBD is position-based): every step the particle positions
go to the daemon with the vertex masses and the time step declared in the mesh; the answer's
``displacement`` is added to this step's predicted (inertial) position. Newton's VBD takes the
predicted position from ``state.particle_f`` (``forward_step``: ``inertia = x + (v + (g +
f / m) dt) dt``), so the driver writes ``particle_f = m * displacement / dt^2``, which moves
the inertial target by exactly ``displacement`` (and, since VBD derives the velocity from the
positions, gives the matching velocity change).

Flags (``flags != 0``: collision off for that vertex), per PROTOCOL.md *Contact per pair*:
VBD's self-contact works on vertex-triangle and edge-edge pairs found by its
``TriMeshCollisionDetector``; Newton 1.8 has no per-particle switch for self-contact
(``ParticleFlags`` has only ACTIVE and PROXY; ACTIVE off would freeze the particle). The
driver therefore wraps the solver's (private) detection step
``SolverVBD._collision_detection_penetration_free`` and, after every detection, writes -1 into
each detected pair that has a flagged vertex (the vertex or any of the triangle's three; any of
the four of an edge-edge pair). The contact force kernel and the penetration-free truncation
(VBD's CCD stand-in, ``apply_planar_truncation_parallel_by_collision``) both skip pairs whose
index is -1, so the flagged pairs get neither a contact force nor a truncation. What stays: the
isotropic per-step cap ``0.5 * 0.85 * (margin + gap)`` that VBD applies to every particle while
self-contact is on (``apply_truncation_ts``), flagged or not; and cloth-vs-shape contact (ball,
box, ground) stays on, as the daemon's flags are about the cloth's contact with itself.

Every other pair stays in (PROTOCOL.md *Contact per pair*): VBD by default skips self-contact
between a vertex and the triangles of its one-ring neighbours, and between edges whose ends are
one ring apart (``particle_topological_contact_filter_threshold = 2``), so a sharp crease, two
triangles sharing no vertex a ring apart, folds through itself unopposed (with self-contact on
from the start and no daemon, the 16 x 16 ball-and-box cloth goes from 0 to 3-6 intersecting
pairs at its border). The driver passes ``--contact-filter-rings 1`` (no topological filter:
only a vertex's own triangles and edges sharing an end are skipped), so VBD's contact covers
every pair the daemon counts.

The step (collision with the shapes + the VBD solve) is recorded once as a Warp CPU graph
(``wp.ScopedCapture``) per self-contact setting: Python launch overhead is otherwise 3-5x the
compute. The first run compiles Warp's kernels (about a minute, cached in ~/.cache/warp).

    untangle serve --session nt &
    python scripts/sims/newton_cloth.py --session nt --mass 0.001 --dt 0.008333 --every 30
    python scripts/sims/newton_cloth.py --session nt --no-untangle --every 30    # baseline
    python scripts/sims/newton_cloth.py --no-daemon --every 30                   # no daemon

``--json`` prints one JSON object per analysed frame and a summary (see scripts/sims/common.py).
"""

from __future__ import annotations

import argparse
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import common  # noqa: E402

SCENES = {
    # n, side (m), drop height (m), cloth offset (x, y) and yaw (rad)
    "ballbox": dict(n=20, side=1.0, height=0.7, offset=(0.10, 0.04), yaw=0.35),
    "ball": dict(n=16, side=0.8, height=0.6, offset=(0.12, 0.05), yaw=0.30),
}


def build(args: argparse.Namespace):
    import warp as wp

    wp.config.quiet = True
    wp.init()
    import newton

    sc = SCENES[args.scene]
    n = args.size or sc["n"]
    h = sc["side"] / (n - 1)
    b = newton.ModelBuilder()
    b.default_shape_cfg.ke = args.contact_ke
    b.default_shape_cfg.kd = args.contact_kd
    b.default_shape_cfg.mu = 0.5
    b.add_ground_plane()
    ball_r = 0.18 if args.scene == "ballbox" else 0.15
    b.add_shape_sphere(
        -1, xform=wp.transform(wp.vec3(0.0, 0.0, ball_r), wp.quat_identity()), radius=ball_r
    )
    if args.scene == "ballbox":
        b.add_shape_box(
            -1,
            xform=wp.transform(
                wp.vec3(0.32, 0.22, 0.08), wp.quat_from_axis_angle(wp.vec3(0, 0, 1), 0.4)
            ),
            hx=0.12,
            hy=0.10,
            hz=0.08,
        )
    x0 = -0.5 * sc["side"] + sc["offset"][0]
    y0 = -0.5 * sc["side"] + sc["offset"][1]
    b.add_cloth_grid(
        pos=wp.vec3(x0, y0, sc["height"]),
        rot=wp.quat_from_axis_angle(wp.vec3(0.0, 0.0, 1.0), sc["yaw"]),
        vel=wp.vec3(0.0, 0.0, 0.0),
        dim_x=n - 1,
        dim_y=n - 1,
        cell_x=h,
        cell_y=h,
        mass=args.mass,
        tri_ke=args.tri_ke,
        tri_ka=args.tri_ke,
        tri_kd=args.tri_kd,
        edge_ke=args.edge_ke,
        edge_kd=0.0,
        particle_radius=args.radius,
    )
    b.color(include_bending=True)
    model = b.finalize(device="cpu")
    model.soft_contact_ke = args.contact_ke
    model.soft_contact_kd = args.contact_kd
    model.soft_contact_mu = 0.5
    return wp, newton, model, h


def make_filter_kernel(wp):
    from newton._src.geometry.tri_mesh_collision import TriMeshCollisionInfo  # noqa: F401

    @wp.kernel
    def drop_flagged_vertex_triangle(
        flags: wp.array(dtype=wp.int32),
        tri_indices: wp.array2d(dtype=wp.int32),
        offsets: wp.array(dtype=wp.int32),
        counts: wp.array(dtype=wp.int32),
        sizes: wp.array(dtype=wp.int32),
        pairs: wp.array(dtype=wp.int32),
    ):
        v = wp.tid()
        c = wp.min(counts[v], sizes[v])
        off = offsets[v]
        for k in range(c):
            t = pairs[2 * (off + k) + 1]
            if t >= 0:
                if (
                    flags[v] != 0
                    or flags[tri_indices[t, 0]] != 0
                    or flags[tri_indices[t, 1]] != 0
                    or flags[tri_indices[t, 2]] != 0
                ):
                    pairs[2 * (off + k) + 1] = -1

    @wp.kernel
    def drop_flagged_edge_edge(
        flags: wp.array(dtype=wp.int32),
        edge_indices: wp.array2d(dtype=wp.int32),
        offsets: wp.array(dtype=wp.int32),
        counts: wp.array(dtype=wp.int32),
        sizes: wp.array(dtype=wp.int32),
        pairs: wp.array(dtype=wp.int32),
    ):
        e = wp.tid()
        c = wp.min(counts[e], sizes[e])
        off = offsets[e]
        mine = flags[edge_indices[e, 2]] != 0 or flags[edge_indices[e, 3]] != 0
        for k in range(c):
            o = pairs[2 * (off + k) + 1]
            if o >= 0:
                if mine or flags[edge_indices[o, 2]] != 0 or flags[edge_indices[o, 3]] != 0:
                    pairs[2 * (off + k) + 1] = -1

    return drop_flagged_vertex_triangle, drop_flagged_edge_edge


def install_flag_filter(wp, solver, model, flags_wp):
    """Wraps the solver's self-contact detection: drops every pair with a flagged vertex."""
    k_vt, k_ee = make_filter_kernel(wp)
    original = solver._collision_detection_penetration_free

    def detect_then_filter(current_state, *a, **kw):
        original(current_state, *a, **kw)
        info = solver.trimesh_collision_info
        wp.launch(
            k_vt,
            dim=model.particle_count,
            inputs=[
                flags_wp,
                model.tri_indices,
                info.vertex_colliding_triangles_offsets,
                info.vertex_colliding_triangles_count,
                info.vertex_colliding_triangles_buffer_sizes,
                info.vertex_colliding_triangles,
            ],
            device="cpu",
        )
        wp.launch(
            k_ee,
            dim=model.edge_count,
            inputs=[
                flags_wp,
                model.edge_indices,
                info.edge_colliding_edges_offsets,
                info.edge_colliding_edges_count,
                info.edge_colliding_edges_buffer_sizes,
                info.edge_colliding_edges,
            ],
            device="cpu",
        )

    solver._collision_detection_penetration_free = detect_then_filter


def run(args: argparse.Namespace) -> dict:
    wp, newton, model, h = build(args)
    nv = model.particle_count
    dt = args.dt
    steps = common.steps_of(args)
    tris = model.tri_indices.numpy().astype(np.int64)
    rest = model.particle_q.numpy().astype(np.float64)
    centred = rest - rest.mean(0)
    _, _, axes = np.linalg.svd(centred, full_matrices=False)
    uv = centred @ axes[:2].T
    tris = common.orient_ccw(tris, uv)
    masses = model.particle_mass.numpy().astype(np.float64)

    pipe = newton.CollisionPipeline(model)
    contacts = pipe.contacts()
    use_sc = args.self_contact != "off"
    solver = newton.solvers.SolverVBD(
        model,
        iterations=args.iterations,
        particle_enable_self_contact=use_sc,
        particle_self_contact_margin=args.thickness,
        particle_self_contact_gap=args.gap,
        particle_topological_contact_filter_threshold=args.contact_filter_rings,
    )
    flags_wp = wp.zeros(nv, dtype=wp.int32, device="cpu")
    if use_sc:
        install_flag_filter(wp, solver, model, flags_wp)
    s0, s1, ctl = model.state(), model.state(), model.control()
    force_wp = s0.particle_f  # external force, read by forward_step

    def simulate():
        pipe.collide(s0, contacts)
        solver.step(s0, s1, ctl, contacts, dt)
        wp.copy(s0.particle_q, s1.particle_q)
        wp.copy(s0.particle_qd, s1.particle_qd)

    graphs = {}

    def graph(sc_on: bool):
        if sc_on not in graphs:
            solver.particle_enable_self_contact = sc_on
            if args.no_graph:
                graphs[sc_on] = None
            else:
                with wp.ScopedCapture(device="cpu") as cap:
                    simulate()
                graphs[sc_on] = cap.graph
        return graphs[sc_on]

    # The captures run the step once each: take them before the first real step, from a
    # copy of the initial state, so the run itself starts at t = 0.
    q0, qd0 = s0.particle_q.numpy().copy(), s0.particle_qd.numpy().copy()
    graph(False)
    if use_sc:
        graph(True)
    s0.particle_q.assign(q0)
    s0.particle_qd.assign(qd0)
    if use_sc:
        solver.rebuild_bvh(s0)

    switch_step = int(round(args.switch_time / dt)) if use_sc else steps + 1
    coupling = common.Coupling(
        args,
        tris,
        uv,
        masses,
        dt,
        args.thickness,
        sim=f"newton-sc-{args.self_contact}",
        extra={"scene": args.scene, "vertices": nv, "mass": args.mass, "switch_step": switch_step},
        self_contact="simulator" if use_sc else "daemon",
    )
    zero_f = np.zeros((nv, 3), dtype=np.float32)
    zero_flags = np.zeros(nv, dtype=np.int32)
    scale = (masses / (dt * dt)).astype(np.float32)[:, None]
    try:
        for step in range(steps):
            pos = s0.particle_q.numpy()
            r = coupling.step(step, pos)
            if coupling.nonfinite:
                break
            if r is not None:
                force_wp.assign(r.displacements * scale)
                flags_wp.assign((r.flags != 0).astype(np.int32))
            else:
                force_wp.assign(zero_f)
                flags_wp.assign(zero_flags)
            sc_on = use_sc and step >= switch_step
            g = graph(sc_on)
            if g is None:
                solver.particle_enable_self_contact = sc_on
                simulate()
            else:
                wp.capture_launch(g)
        s = coupling.summary(final_min_z=float(s0.particle_q.numpy()[:, 2].min()))
    finally:
        coupling.close()
    return s


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    common.add_common_args(p)
    p.add_argument(
        "--self-contact",
        choices=["after", "off"],
        default="after",
        help="VBD self-contact: switched on at --switch-time (after), or never (off)",
    )
    p.add_argument("--switch-time", type=float, default=0.8, help="seconds (default 0.8)")
    p.add_argument("--iterations", type=int, default=5, help="VBD iterations per step")
    p.add_argument("--thickness", type=float, default=0.006, help="self-contact margin (m)")
    p.add_argument("--gap", type=float, default=0.014, help="extra self-contact detection (m)")
    p.add_argument(
        "--contact-filter-rings",
        type=int,
        default=1,
        help="VBD skips self-contact pairs within this many edge rings (newton's default 2; "
        "1 or 0: only a vertex's own triangles and edges sharing an end, as the daemon counts)",
    )
    p.add_argument("--radius", type=float, default=0.006, help="particle radius (shape contact)")
    p.add_argument("--tri-ke", type=float, default=5.0e2, help="membrane stiffness")
    p.add_argument("--tri-kd", type=float, default=1.0e-2, help="membrane damping")
    p.add_argument("--edge-ke", type=float, default=1.0e-3, help="bending stiffness")
    p.add_argument("--contact-ke", type=float, default=1.0e2, help="contact stiffness")
    p.add_argument("--contact-kd", type=float, default=1.0e-2, help="contact damping")
    p.add_argument("--no-graph", action="store_true", help="launch kernels one by one (slow)")
    args = p.parse_args(argv)
    if args.scene not in SCENES:
        p.error(f"--scene must be one of {sorted(SCENES)}")
    return common.main_guard(lambda: run(args))


if __name__ == "__main__":
    sys.exit(main())
