#!/usr/bin/env python3
"""MeshLab's view of `untangle resolve`: every built-in scene is resolved, and MeshLab
(pymeshlab's per-face self-intersection selection) must find no self-intersecting face in the
result. The input scenes are checked too, so a MeshLab that sees nothing cannot pass silently:
at least one input must show self-intersections.

Usage: scripts/meshlab_resolve_check.py [path/to/untangle] [--mode forces|displace]
Prints one line per scene and a closing `N passed, M failed` line; exits 1 on any failure.
"""
import argparse
import subprocess
import sys
import tempfile
from pathlib import Path

import pymeshlab


def self_intersecting_faces(path: Path) -> int:
    ms = pymeshlab.MeshSet()
    ms.load_new_mesh(str(path))
    ms.compute_selection_by_self_intersections_per_face()
    return ms.current_mesh().selected_face_number()


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("untangle", nargs="?", default="target/release/untangle")
    ap.add_argument("--mode", default="forces", choices=["forces", "displace"])
    args = ap.parse_args()
    exe = args.untangle
    names = subprocess.run([exe, "scene", "--list"], check=True, capture_output=True, text=True).stdout.split()
    if not names:
        print("no scenes listed", file=sys.stderr)
        return 1
    passed = failed = 0
    tangled_inputs = 0
    with tempfile.TemporaryDirectory() as tmp:
        for name in names:
            src = Path(tmp) / f"{name}.obj"
            dst = Path(tmp) / f"{name}.resolved.obj"
            subprocess.run([exe, "scene", name, "-o", str(src)], check=True)
            before = self_intersecting_faces(src)
            tangled_inputs += before > 0
            r = subprocess.run([exe, "resolve", str(src), "-o", str(dst), "--mode", args.mode], capture_output=True, text=True)
            after = self_intersecting_faces(dst) if dst.exists() else -1
            ok = r.returncode == 0 and after == 0
            print(f"{'ok  ' if ok else 'FAIL'} {name}: exit {r.returncode}, MeshLab self-intersecting faces {before} -> {after}")
            if not ok:
                print(r.stdout + r.stderr, file=sys.stderr)
            passed += ok
            failed += not ok
    if tangled_inputs == 0:
        print("FAIL MeshLab found no self-intersection in any input scene")
        failed += 1
    print(f"{passed} passed, {failed} failed")
    return 0 if failed == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
