#!/usr/bin/env python3
"""GIA speed beside MeshLab and MeshLib, measured in one run on the same meshes.

    python3 scripts/bench_gia.py            # all four sheet sizes (2450 .. 318k triangles)
    python3 scripts/bench_gia.py --quick    # the two small ones
    python3 scripts/bench_gia.py --obj FILE.obj ...   # and a table of these files (garments)

Runs `cargo bench --bench gia_table -- --json` for untangle's figures (medians), writes each
`tangled_sheet` as OBJ with `untangle scene`, and times on that OBJ:
  * MeshLab (pymeshlab) `compute_selection_by_self_intersections_per_face`,
  * MeshLib `findSelfCollidingTriangles`, and `findSelfCollidingEdgeTrisPrecise` +
    `orderSelfIntersectionContours` (exact segments and ordered contours: the closest peer of
    untangle's segments + path assembly),
each the median of REPS runs. The paper's Table 1 (P4 3 GHz, find segments + assemble paths) is
shown for the two sizes it has. Prints a Markdown table.

With `--obj`, a second table times each given OBJ file the same way beside untangle's cold
analysis: `untangle analyze FILE --json`, a fresh process each run, its `timings_ms.total` (the
analysis as `untangle analyze` runs it, reading the file not included), median of REPS runs.
`--no-sheets` skips the sheet table.
"""
import json
import os
import statistics
import subprocess
import tempfile
import time

REPS = 5
PAPER_MS = {2450: 32 + 1, 31250: 360 + 15}  # Table 1, the "few paths" rows: segments + assembly


def median_time(fn, reps=REPS):
    ts = []
    for _ in range(reps):
        t = time.perf_counter()
        fn()
        ts.append((time.perf_counter() - t) * 1e3)
    return statistics.median(ts)


def meshlib_times(mr, obj):
    """MeshLib's fast (float) detection and its exact segments + ordered contours on `obj`:
    (fast ms, exact ms, contours), each a median of REPS runs."""
    m = mr.loadMesh(obj)
    tris = median_time(lambda: mr.findSelfCollidingTriangles(m))
    b = m.computeBoundingBox()
    conv = mr.getToIntConverter(mr.Box3d(mr.Vector3d(b.min.x, b.min.y, b.min.z), mr.Vector3d(b.max.x, b.max.y, b.max.z)))
    contours = []

    def precise():
        et = mr.findSelfCollidingEdgeTrisPrecise(mr.MeshPart(m), conv)
        contours.append(mr.orderSelfIntersectionContours(m.topology, et).size())

    prec = median_time(precise)
    return tris, prec, contours[-1]


def meshlab_time(pymeshlab, obj):
    ms = pymeshlab.MeshSet()
    ms.load_new_mesh(obj)
    return median_time(lambda: ms.compute_selection_by_self_intersections_per_face())


def file_rows(exe, paths):
    """The table of `--obj` files: untangle's cold analysis against MeshLab and MeshLib."""
    import pymeshlab
    import meshlib.mrmeshpy as mr

    print("| file | triangles | intersecting faces | paths | untangle ms | MeshLab ms | MeshLib fast ms | MeshLib exact ms | vs MeshLab | vs MeshLib fast | vs MeshLib exact |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for obj in paths:
        runs = []
        for _ in range(REPS):
            out = subprocess.run([exe, "analyze", obj, "--json"], check=True, capture_output=True, text=True).stdout
            runs.append(json.loads(out))
        ours = statistics.median(r["timings_ms"]["total"] for r in runs)
        r = runs[0]
        meshlab = meshlab_time(pymeshlab, obj)
        fast, exact, _ = meshlib_times(mr, obj)
        print(
            f"| {os.path.basename(obj)} | {r['triangles']} | {len({f for pair in r['intersecting_faces'] for f in pair})} | {len(r['paths'])} "
            f"| {ours:.2f} | {meshlab:.1f} | {fast:.1f} | {exact:.1f} "
            f"| {meshlab / ours:.1f}x | {fast / ours:.1f}x | {exact / ours:.1f}x |"
        )
    print("\n(medians; untangle's is `timings_ms.total` of `untangle analyze --json`, a fresh process each run)")


def main():
    import argparse

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="the two small sheets only")
    ap.add_argument("--obj", nargs="+", action="extend", default=[], metavar="FILE",
                    help="also time these OBJ files (in the order given)")
    ap.add_argument("--no-sheets", action="store_true", help="skip the sheet table (needs --obj)")
    args = ap.parse_args()
    if args.no_sheets and not args.obj:
        ap.error("--no-sheets needs --obj FILE ...")
    quick, objs = args.quick, args.obj
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    exe = os.path.join(root, "target", "release", "untangle")
    subprocess.run(["cargo", "build", "--release", "--quiet", "--bin", "untangle"], cwd=root, check=True)
    if args.no_sheets:
        file_rows(exe, objs)
        return
    bench = ["cargo", "bench", "--quiet", "--bench", "gia_table", "--", "--json"] + (["--quick"] if quick else [])
    rows = [json.loads(l) for l in subprocess.run(bench, cwd=root, check=True, capture_output=True, text=True).stdout.splitlines() if l.startswith("{")]

    import pymeshlab
    import meshlib.mrmeshpy as mr

    print("| triangles | paths | untangle cold ms | untangle warm ms | incremental ms | drift ms (mean) | MeshLab ms | MeshLib tris ms | MeshLib precise+contours ms | contours | vs MeshLab | vs MeshLib | vs paper |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as tmp:
        for r in rows:
            obj = os.path.join(tmp, f"sheet{r['size']}.obj")
            subprocess.run([exe, "scene", "tangled_sheet", "--size", str(r["size"]), "-o", obj], check=True)
            meshlab = meshlab_time(pymeshlab, obj)
            tris, prec, contours = meshlib_times(mr, obj)
            ours = r["cold_ms"]
            paper = PAPER_MS.get(r["triangles"])
            print(
                f"| {r['triangles']} | {r['paths']} | {r['cold_ms']:.2f} | {r['warm_ms']:.2f} | {r['incremental_ms']:.2f} "
                f"| {r['drift_ms']:.2f} ({r['drift_mean_ms']:.2f}) "
                f"| {meshlab:.1f} | {tris:.1f} | {prec:.1f} | {contours} "
                f"| {meshlab / ours:.1f}x | {prec / ours:.1f}x | {'%.0fx' % (paper / ours) if paper else '-'} |"
            )
    print(f"\n(threads: {rows[0]['threads'] if rows else '?'}; medians; ratios use untangle's cold figure, the whole analysis as `untangle analyze` runs it)")
    if objs:
        print()
        file_rows(exe, objs)


if __name__ == "__main__":
    main()
