#!/usr/bin/env python3
"""MeshLab's view of `untangle resolve`: every built-in scene is resolved, and MeshLab
(pymeshlab's per-face self-intersection selection) must find no self-intersecting face in the
result. The input scenes are checked too, so a MeshLab that sees nothing cannot pass silently:
at least one input must show self-intersections.

Usage: scripts/meshlab_resolve_check.py [path/to/untangle] [--mode forces|displace]
                                        [--extra NAME:SIZE ...] [--obj FILE ...]
Prints one line per scene (exit code, MeshLab's count before and after, and resolve's own
summary: iterations, RMS edge-length change, RMS displacement as a fraction of the bounding-box
diagonal) and a closing `N passed, M failed` line; exits 1 on any failure. `--extra` adds a scene
at a given size (e.g. `--extra tangled_sheet:126`); the README's resolve table is this output.
`--obj` resolves the given OBJ files instead of the built-in scenes.
"""
import shutil
import argparse
import json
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
    ap.add_argument("--extra", action="append", default=[], metavar="NAME:SIZE",
                    help="also resolve scene NAME at size SIZE")
    ap.add_argument("--obj", action="append", default=[], metavar="FILE",
                    help="resolve this OBJ file instead of the built-in scenes")
    args = ap.parse_args()
    exe = args.untangle
    if args.obj:
        names = []
    else:
        names = subprocess.run([exe, "scene", "--list"], check=True, capture_output=True, text=True).stdout.split()
        if not names:
            print("no scenes listed", file=sys.stderr)
            return 1
    runs = [(name, None) for name in names] + [(f, "obj") for f in args.obj]
    for e in args.extra:
        name, _, size = e.partition(":")
        runs.append((name, int(size)))
    passed = failed = 0
    tangled_inputs = 0
    with tempfile.TemporaryDirectory() as tmp:
        for name, size in runs:
            label = name if size is None else f"{name} {size}"
            stem = Path(name).stem if size == "obj" else name
            src = Path(tmp) / f"{stem}-{size}.obj"
            dst = Path(tmp) / f"{stem}-{size}.resolved.obj"
            if size == "obj":
                label = stem
                shutil.copyfile(name, src)
            else:
                cmd = [exe, "scene", name, "-o", str(src)] + ([] if size is None else ["--size", str(size)])
                subprocess.run(cmd, check=True)
            before = self_intersecting_faces(src)
            tangled_inputs += before > 0
            r = subprocess.run([exe, "resolve", str(src), "-o", str(dst), "--mode", args.mode, "--json"],
                               capture_output=True, text=True)
            after = self_intersecting_faces(dst) if dst.exists() else -1
            ok = r.returncode == 0 and after == 0
            summary = ""
            lines = r.stdout.strip().splitlines()
            if lines:
                try:
                    s = json.loads(lines[-1])["summary"]
                    summary = (f"; {s['initial_pairs']} pairs, {s['iterations']} iterations, "
                               f"RMS edge change {100 * s['rms_edge_change']:.1f}%, "
                               f"RMS displacement {100 * s['rms_displacement']:.1f}%")
                except (ValueError, KeyError):
                    ok = False
            print(f"{'ok  ' if ok else 'FAIL'} {label}: exit {r.returncode}, MeshLab self-intersecting faces {before} -> {after}{summary}")
            if not ok:
                print(r.stdout[-2000:] + r.stderr, file=sys.stderr)
            passed += ok
            failed += not ok
    if tangled_inputs == 0:
        print("FAIL MeshLab found no self-intersection in any input scene")
        failed += 1
    print(f"{passed} passed, {failed} failed")
    return 0 if failed == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
