#!/usr/bin/env python3
"""The IPC Toolkit's view of `untangle resolve --thickness H`: the result must be a valid start
for a solver of the IPC family. For each case (built-in scenes made by `untangle scene`, and
garment fixtures given with --obj), `untangle resolve IN -o OUT --thickness H` must exit 0, and
on OUT ipctk (PyPI `ipctk`) must find no intersection (`has_intersections`) and a minimum
distance of at least H over its collision candidates (`NormalCollisions.compute_minimum_distance`,
which returns the *squared* distance: its square root is compared). ipctk's candidates are
every vertex-face pair whose face does not hold the vertex and every edge-edge pair sharing no
vertex, a superset of the pairs of triangles sharing no vertex that resolve separates.

So that the check cannot pass without looking, the inputs must show intersections to ipctk (at
least one of them), and plain `untangle resolve` (without --thickness) must leave at least one
result closer than H by ipctk.

Usage: scripts/ipctk_check.py [--untangle PATH] [--case NAME:H ...] [--obj FILE:H ...]
Prints one line per case and a closing `N passed, M failed` line; exits 1 on any failure.
"""
from __future__ import annotations

import argparse
import json
import math
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import ipctk
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from untangle_cli import find_binary, write_scene  # noqa: E402

# Built-in scenes and thicknesses (world units; the scenes' mean edges are 0.03 to 0.1).
CASES = [("slotted_cards", 0.02), ("default", 0.005), ("crease_bli", 0.02),
         ("tangled_sheet", 0.005), ("cone", 0.005)]


def read_obj(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """Positions and triangles (n-gons split into fans) of an OBJ, faces from 1 or negative."""
    verts: list[list[float]] = []
    faces: list[list[int]] = []
    for line in path.read_text().splitlines():
        t = line.split()
        if not t:
            continue
        if t[0] == "v":
            verts.append([float(x) for x in t[1:4]])
        elif t[0] == "f":
            idx = []
            for c in t[1:]:
                i = int(c.split("/")[0])
                idx.append(i - 1 if i > 0 else len(verts) + i)
            for k in range(1, len(idx) - 1):
                faces.append([idx[0], idx[k], idx[k + 1]])
    return np.asarray(verts, dtype=np.float64), np.asarray(faces, dtype=np.int32)


def ipc_view(path: Path, h: float) -> tuple[bool, float]:
    """ipctk's intersection check and its minimum distance (not squared; inf when no candidate
    pair is within 2 H)."""
    v, f = read_obj(path)
    e = ipctk.edges(f)
    mesh = ipctk.CollisionMesh(v, e, f)
    intersects = ipctk.has_intersections(mesh, v)
    collisions = ipctk.NormalCollisions()
    collisions.build(mesh, v, 2.0 * h)
    d2 = collisions.compute_minimum_distance(mesh, v) if len(collisions) else math.inf
    return bool(intersects), math.sqrt(d2)


def resolve(exe: str, src: Path, dst: Path, h: float | None) -> tuple[int, dict]:
    cmd = [exe, "resolve", str(src), "-o", str(dst), "--json"]
    if h is not None:
        cmd += ["--thickness", repr(h)]
    r = subprocess.run(cmd, capture_output=True, text=True)
    summary: dict = {}
    for line in r.stdout.strip().splitlines()[-1:]:
        try:
            summary = json.loads(line)["summary"]
        except (ValueError, KeyError):
            pass
    if r.returncode != 0 and r.stderr.strip():
        print(f"    {r.stderr.strip()}")
    return r.returncode, summary


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--untangle", help="the untangle binary (default: target/release)")
    ap.add_argument("--case", action="append", default=[], metavar="NAME:H",
                    help="a built-in scene and its thickness (replaces the default cases)")
    ap.add_argument("--obj", action="append", default=[], metavar="FILE:H",
                    help="also an OBJ file and its thickness")
    args = ap.parse_args()
    exe = find_binary(args.untangle)
    cases = [(n, float(h)) for n, _, h in (c.rpartition(":") for c in args.case)] or CASES
    runs = [(name, h, False) for name, h in cases]
    runs += [(f, float(h), True) for f, _, h in (o.rpartition(":") for o in args.obj)]
    passed = failed = 0
    tangled_inputs = 0
    too_close_without = 0
    with tempfile.TemporaryDirectory() as tmp:
        for name, h, is_file in runs:
            stem = Path(name).stem
            src = Path(tmp) / f"{stem}.obj"
            if is_file:
                shutil.copyfile(name, src)
            else:
                write_scene(exe, name, str(src))
            inter_in, _ = ipc_view(src, h)
            tangled_inputs += inter_in
            plain = Path(tmp) / f"{stem}.plain.obj"
            rc_plain, _ = resolve(exe, src, plain, None)
            if rc_plain == 0:
                _, d_plain = ipc_view(plain, h)
                too_close_without += d_plain < h
            else:
                d_plain = float("nan")
            dst = Path(tmp) / f"{stem}.thick.obj"
            rc, s = resolve(exe, src, dst, h)
            if dst.exists() and dst.stat().st_size > 0:
                inter, d = ipc_view(dst, h)
            else:
                inter, d = True, float("nan")
            t = s.get("thickness") or {}
            ok = rc == 0 and not inter and d >= h and t.get("met") is True
            passed += ok
            failed += not ok
            print(f"{'ok  ' if ok else 'FAIL'} {stem} H={h}: exit {rc}; input intersects (ipctk): "
                  f"{inter_in}; output intersects: {inter}; ipctk minimum distance {d:.6g} "
                  f"(plain resolve: {d_plain:.6g}); resolve says {t.get('min_distance')}, "
                  f"{t.get('rounds')} rounds, separation edge change "
                  f"{100 * t.get('rms_edge_change', math.nan):.2f}%, total RMS edge change "
                  f"{100 * s.get('rms_edge_change', math.nan):.2f}%")
    if tangled_inputs == 0:
        print("FAIL: ipctk found no input intersecting: the check is not looking")
        failed += 1
    if too_close_without == 0:
        print("FAIL: every plain resolve was already H apart by ipctk: the thickness is not tested")
        failed += 1
    print(f"{passed} passed, {failed} failed")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
