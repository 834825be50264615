#!/usr/bin/env python3
"""Compare `untangle analyze` with MeshLab's self-intersection selection on every scene.

For each built-in scene (or the given OBJ files): writes the scene with `untangle scene`, runs
`untangle analyze --json`, loads the OBJ in pymeshlab and runs
`compute_selection_by_self_intersections_per_face`. MeshLab's rule (vcglib
`Clean::TestFaceFaceIntersection`): pairs sharing no vertex get a full triangle/triangle test;
pairs sharing an edge are never reported; pairs sharing one vertex are reported only if the
edge opposite the shared vertex, shrunk half-way toward it, crosses the other face strictly
inside. So the faces MeshLab must select are:

    the faces of our intersecting pairs that share no vertex
  + the faces of our vertex-sharing pairs that MeshLab itself confirms (tested one pair at a time)

and that set must equal MeshLab's selection exactly. On scenes marked degenerate (exact contacts,
decided by MeshLab in floating point and by us with symbolic perturbation) MeshLab's selection
must only be a subset. With `--random N`, also N random tangles (built-in scenes with every
vertex moved at random, seeded). Prints a table; exits 1 on any disagreement.

Usage: meshlab_check.py [--untangle BIN] [--scene NAME ...] [--size N] [--obj FILE ...]
                        [--random N] [--seed S]
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile

import numpy as np
import pymeshlab

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import untangle_cli  # noqa: E402
from gia_oracle import load_obj  # noqa: E402


def meshlab_selection(V, F):
    ms = pymeshlab.MeshSet()
    ms.add_mesh(pymeshlab.Mesh(vertex_matrix=V, face_matrix=F.astype(np.int32)))
    ms.compute_selection_by_self_intersections_per_face()
    return set(np.nonzero(ms.current_mesh().face_selection_array())[0].tolist())


def meshlab_confirms(V, F, a, b):
    """MeshLab's verdict on the single pair (a, b), in a mesh of just those two faces."""
    verts = sorted(set(F[a].tolist()) | set(F[b].tolist()))
    remap = {v: i for i, v in enumerate(verts)}
    sub = np.array([[remap[v] for v in F[a]], [remap[v] for v in F[b]]], dtype=np.int32)
    return len(meshlab_selection(V[verts], sub)) == 2


def check(V, F, pairs, degenerate):
    sel = meshlab_selection(V, F)
    plain, shared, confirmed = set(), [], set()
    for a, b in pairs:
        if set(F[a].tolist()) & set(F[b].tolist()):
            shared.append((a, b))
            if meshlab_confirms(V, F, a, b):
                confirmed |= {a, b}
        else:
            plain |= {a, b}
    expected = plain | confirmed
    ok = sel <= expected if degenerate else sel == expected
    return ok, sel, plain, shared, confirmed, expected


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--untangle")
    ap.add_argument("--scene", action="append")
    ap.add_argument("--size", type=int)
    ap.add_argument("--obj", action="append", default=[])
    ap.add_argument("--random", type=int, default=0)
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args()
    binary = untangle_cli.find_binary(args.untangle)
    jobs = []
    scenes = untangle_cli.SCENES
    if args.scene:
        known = dict(scenes)
        scenes = [(s, known.get(s, False)) for s in args.scene]
    tmp = tempfile.mkdtemp(prefix="meshlab_check_")
    if not args.obj or args.scene:
        for name, degenerate in scenes:
            path = os.path.join(tmp, f"{name}.obj")
            untangle_cli.write_scene(binary, name, path, args.size)
            jobs.append((name, path, degenerate))
    for path in args.obj:
        jobs.append((os.path.basename(path), path, False))
    for path in untangle_cli.random_tangles(binary, tmp, args.random, args.seed):
        jobs.append((os.path.basename(path)[:-4], path, False))

    print(f"{'scene':<24} {'tris':>7} {'pairs':>6} {'vshare':>6} {'meshlab':>8} {'expected':>8}  result")
    failed = 0
    for name, path, degenerate in jobs:
        try:
            report = untangle_cli.analyze(binary, path)
            V, F, _ = load_obj(path)
            pairs = [tuple(p) for p in report["intersecting_pairs"]]
            ok, sel, plain, shared, confirmed, expected = check(V, F, pairs, degenerate)
        except Exception as e:  # a failure to run is a failure of the check
            print(f"{name:<24} ERROR {e}")
            failed += 1
            continue
        verdict = "ok" if ok else "DISAGREE"
        if degenerate:
            verdict += " (degenerate: MeshLab's selection must be a subset)"
        print(f"{name:<24} {len(F):>7} {len(pairs):>6} {len(shared):>6} {len(sel):>8} {len(expected):>8}  {verdict}")
        if not ok:
            failed += 1
            print(f"    MeshLab only: {sorted(sel - expected)[:20]}")
            print(f"    ours only:    {sorted(expected - sel)[:20]}")
    if failed:
        print(f"{failed} scene(s) disagree with MeshLab")
        sys.exit(1)
    print("MeshLab agrees on every scene")


if __name__ == "__main__":
    main()
