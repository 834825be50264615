"""A cloth read from an OBJ file, kept untangled by the untangle sidecar.

``untangle_client.read_obj`` reads the file (``v``, ``vt``, ``f v/vt[/vn]``, polygons split into
triangles) into the arrays ``Client.set_mesh`` takes, with one uv per face corner so uv seams are
kept. The mesh declares a mass for every vertex and the time step, so the answers are in
physical units.

The simulator is a toy: gravity with air drag, no springs and no contact, so only the
corrections change the cloth's shape. Every step it adds the answer's ``displacements`` (the
position-based form of the correction; the velocities take gravity only, so a correction does
not keep moving a vertex after its step). It stands in for continuous collision detection by
limiting how far a vertex may move in one step, and switches that limit off for every vertex
the daemon flags, as a simulator switches CCD off there.

    Terminal 1:  untangle serve --session demo
    Terminal 2:  untangle scene default -o /tmp/default.obj      # or any OBJ with uvs
                 python clients/python/examples/from_obj.py /tmp/default.obj --session demo

It prints ``frame F status S units U pairs P flagged K max_step X`` every 20 frames (and every
frame whose status is not ok), and last ``summary first_pairs P0 last_pairs P1 frames N``. The
exit code is 0 when every frame was answered, 1 on an error (the message names it).
"""

from __future__ import annotations

import argparse
import sys

import numpy as np

import untangle_client as uc

DT = 1.0 / 120.0
"""Time step, seconds."""
MASS = 0.001
"""The mass of every vertex, kilograms."""
GRAVITY = np.array([0.0, 0.0, -9.81], dtype=np.float32)
DRAG = 8.0
"""Air drag, 1/s: the fall's terminal speed is 9.81 / DRAG m/s."""


def mean_edge_length(positions: np.ndarray, triangles: np.ndarray) -> float:
    """The mean length of the triangles' edges."""
    p = positions[triangles]  # (T, 3 corners, 3)
    edges = p - np.roll(p, 1, axis=1)
    return float(np.linalg.norm(edges, axis=2).mean())


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("obj", help="an OBJ file with uvs (f v/vt or v/vt/vn)")
    ap.add_argument("--session", default="demo")
    ap.add_argument("--frames", type=int, default=300)
    args = ap.parse_args(argv)

    try:
        mesh = uc.read_obj(args.obj)
    except (OSError, ValueError) as e:
        print(f"from_obj: {e}", file=sys.stderr)
        return 1
    n = mesh.vertex_count
    print(f"{args.obj}: {n} vertices, {len(mesh.triangles)} triangles, {len(mesh.uv)} uvs")
    x = mesh.positions.copy()
    velocity = np.zeros_like(x)
    # The toy's stand-in for CCD: no vertex moves more than half the mean edge length a step.
    max_move = 0.5 * mean_edge_length(x, mesh.triangles)

    first_pairs = last_pairs = 0
    try:
        with uc.Client(session=args.session, timeout=5.0, expected_vertices=n) as client:
            client.set_mesh(
                mesh.triangles,
                mesh.uv,
                uv_indices=mesh.uv_indices,
                vertex_count=n,
                mass=MASS,
                dt=DT,
            )
            for frame in range(args.frames):
                r = client.step(x, frame=frame)
                if not r.ok:
                    print(f"frame {frame} answered {r.status}: {r.reason}", file=sys.stderr)
                # A rejected frame's corrections and flags are zero: it steps without them.
                if frame == 0:
                    first_pairs = r.report["intersecting_pairs"]
                last_pairs = r.report["intersecting_pairs"]
                if frame % 20 == 0 or not r.ok:
                    print(
                        f"frame {frame} status {r.status} units {r.report['units']} "
                        f"pairs {r.report['intersecting_pairs']} flagged {r.report['flagged_vertices']} "
                        f"max_step {r.report['max_step']:.3f}"
                    )
                velocity += DT * GRAVITY
                velocity *= 1.0 - DRAG * DT
                step = DT * velocity + r.displacements
                length = np.linalg.norm(step, axis=1)
                limited = (r.flags == 0) & (length > max_move)  # CCD stays on where not flagged
                step[limited] *= (max_move / length[limited])[:, None]
                x += step
    except (TimeoutError, ValueError) as e:
        print(f"from_obj: {e}", file=sys.stderr)
        return 1
    print(f"summary first_pairs {first_pairs} last_pairs {last_pairs} frames {args.frames}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
