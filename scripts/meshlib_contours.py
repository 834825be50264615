#!/usr/bin/env python3
"""Compare `untangle analyze` with MeshLib on every scene: world chains, kinds, inside regions.

For each built-in scene (or the given OBJ files): writes the scene with `untangle scene`, runs
`untangle analyze --json`, and loads the OBJ in MeshLib (PyPI `meshlib`).

1. Contours: MeshLib's `findSelfCollidingEdgeTrisPrecise` + `orderSelfIntersectionContours`
   gives two contours per world chain (one per orientation). Our world chains, from the report:
   one per pair of partner paths (two for a pair split from a CROSS, which is two chains through
   one loop vertex), one per self-partnered path. MeshLib's count must be twice ours.
2. Pairs: the triangle pairs of MeshLib's crossings (each crossing edge's faces against the
   crossed triangle) must be exactly our `intersecting_pairs`.
3. Kinds and inside regions: `gia_oracle.py` rebuilds the analysis from MeshLib's exact
   edge/triangle crossings alone (chains, the kind rules of the paper, inside regions). The
   sorted (kind, split_from, inside vertices) of every path must equal ours, with inside regions
   compared for CLOSED, LL, BB and II paths (BLI's disc and BI's none are left out). The oracle
   decides sides by parity: walking along mesh edges (never through the path's loop vertices),
   each edge the path crosses an odd number of times changes the side; the smaller side is
   inside. So an inside vertex counts even where the inside region reaches it only through
   triangle interiors (a pocket of the path around a vertex).

With `--random N`, also N random tangles (built-in scenes with every vertex moved at random,
seeded), compared in the same way. Where an inside region is not decided by the rules alone
(two sides of equal size, which the engine breaks by vertex numbers), the inside regions of that
mesh are not compared, and the line says so.

On scenes marked degenerate both implementations break ties by their own rules, so there the
numbers are printed, not compared. Exits 1 on any disagreement.

Usage: meshlib_contours.py [--untangle BIN] [--scene NAME ...] [--size N] [--obj FILE ...]
                           [--random N] [--seed S]
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import untangle_cli  # noqa: E402
from gia_oracle import Oracle, load_obj, meshlib_crossings, untangle_signature, untangle_world_chains  # noqa: E402


def kinds(sig):
    out = {}
    for k, s, _ in sig:
        key = k + (f"<{s}" if s else "")
        out[key] = out.get(key, 0) + 1
    return " ".join(f"{k}:{v}" for k, v in sorted(out.items())) or "-"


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
    scenes = untangle_cli.SCENES
    if args.scene:
        known = dict(scenes)
        scenes = [(s, known.get(s, False)) for s in args.scene]
    tmp = tempfile.mkdtemp(prefix="meshlib_contours_")
    jobs = []
    if not args.obj or args.scene:
        for name, degenerate in scenes:
            path = os.path.join(tmp, f"{name}.obj")
            untangle_cli.write_scene(binary, name, path, args.size)
            jobs.append((name, path, degenerate))
    for path in args.obj:
        jobs.append((os.path.basename(path), path, False))
    for path in untangle_cli.random_tangles(binary, tmp, args.random, args.seed):
        jobs.append((os.path.basename(path)[:-4], path, "random"))

    print(f"{'scene':<24} {'contours':>8} {'chains':>6} {'oracle':>6}  {'kinds (ours)':<34} result")
    failed = 0
    for name, path, degenerate in jobs:
        try:
            report = untangle_cli.analyze(binary, path)
            V, F, UV = load_obj(path)
            crossings, contours = meshlib_crossings(V, F)
            oracle = Oracle(V, F, UV, crossings)
        except Exception as e:
            print(f"{name:<24} ERROR {e}")
            failed += 1
            continue
        chains = untangle_world_chains(report)
        ours, theirs = untangle_signature(report), oracle.signature()
        note = ""
        if degenerate == "random":
            degenerate = False
        if oracle.uncertain:
            ours = sorted((k, s, ()) for k, s, _ in ours)
            theirs = sorted((k, s, ()) for k, s, _ in theirs)
            why = [x for x in oracle.problems if not x.startswith("BLI")]
            note = " (inside regions not compared: " + why[-1] + ")"
        problems = []
        if contours != 2 * chains:
            problems.append(f"MeshLib has {contours} contours, we have {chains} world chains")
        our_pairs = sorted(tuple(p) for p in report["intersecting_pairs"])
        if our_pairs != oracle.pairs:
            only_ours = sorted(set(our_pairs) - set(oracle.pairs))[:5]
            only_theirs = sorted(set(oracle.pairs) - set(our_pairs))[:5]
            problems.append(f"pairs differ: ours only {only_ours}, MeshLib only {only_theirs}")
        if ours != theirs:
            problems.append(f"kinds/inside differ: oracle has {kinds(theirs)}")
            for a, b in zip(ours, theirs):
                if a != b:
                    problems.append(f"first difference: ours {a[:2]} inside {len(a[2])} vs oracle {b[:2]} inside {len(b[2])}")
                    break
        if oracle.problems and ours != theirs:
            problems.append("oracle notes: " + "; ".join(oracle.problems[:3]))
        if degenerate:
            verdict = "degenerate: not compared" + (f" ({problems[0]})" if problems else "")
        else:
            verdict = ("ok" if not problems else "DISAGREE") + note
        print(f"{name:<24} {contours:>8} {chains:>6} {oracle.world_chain_count():>6}  {kinds(ours):<34} {verdict}")
        if problems and not degenerate:
            failed += 1
            for p in problems:
                print(f"    {p}")
    if failed:
        print(f"{failed} scene(s) disagree with MeshLib")
        sys.exit(1)
    print("MeshLib agrees on every scene")


if __name__ == "__main__":
    main()
