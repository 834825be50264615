#!/usr/bin/env python3
"""Collapse a garment through itself: flatten it toward its mid-plane with a smooth wobble.

The garment is squashed along its thinnest bounding-box axis toward the mid-plane of that axis,
keeping `--keep` of each vertex's distance from it, and then every vertex moves along that axis
by `--amplitude` (a fraction of the garment's extent along the axis) times a smooth field of the
vertex's original position: the mean of `--waves` cosines with directions and phases drawn from
`--seed`, of wavelength `--wavelength` (a fraction of the bounding-box diagonal). Front and back
start on either side of the mid-plane at different points of that field, so where the wobble
moves the back further forward than the squashed gap, they pass through each other: a garment
that fell flat through itself, in many places. Deterministic for given arguments. Only `v` lines
change, so the output is the input (materials, groups, normals, uvs, faces) with new positions.

Usage: garment_collapse.py IN.obj OUT.obj [--keep K] [--amplitude A] [--wavelength L]
       [--waves N] [--seed S]
"""

import argparse
import math
import random


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("input")
    ap.add_argument("output")
    ap.add_argument("--keep", type=float, default=0.1, help="share of the depth kept")
    ap.add_argument("--amplitude", type=float, default=0.1, help="of the extent along the axis")
    ap.add_argument("--wavelength", type=float, default=0.15, help="of the bounding-box diagonal")
    ap.add_argument("--waves", type=int, default=6)
    ap.add_argument("--seed", type=int, default=1)
    a = ap.parse_args()
    with open(a.input) as f:
        lines = f.readlines()
    pts = [[float(t) for t in l.split()[1:4]] for l in lines if l.startswith("v ")]
    if not pts:
        raise SystemExit(f"{a.input}: no vertices")
    lo = [min(p[k] for p in pts) for k in range(3)]
    hi = [max(p[k] for p in pts) for k in range(3)]
    ext = [h - l for h, l in zip(hi, lo)]
    axis = min(range(3), key=lambda k: ext[k])
    mid = 0.5 * (lo[axis] + hi[axis])
    diag = math.dist(lo, hi)
    rng = random.Random(a.seed)
    waves = []
    for _ in range(a.waves):
        # A direction uniform on the sphere, so the field varies across the depth too.
        z = rng.uniform(-1.0, 1.0)
        t = rng.uniform(0.0, 2.0 * math.pi)
        r = math.sqrt(1.0 - z * z)
        k = 2.0 * math.pi / (a.wavelength * diag)
        waves.append(([k * r * math.cos(t), k * r * math.sin(t), k * z], rng.uniform(0, 2 * math.pi)))
    amp = a.amplitude * ext[axis]
    with open(a.output, "w") as out:
        for line in lines:
            if line.startswith("v "):
                toks = line.split()
                p = [float(t) for t in toks[1:4]]
                field = sum(math.cos(sum(d * x for d, x in zip(dirn, p)) + ph) for dirn, ph in waves)
                field /= max(1, len(waves)) ** 0.5
                q = list(p)
                q[axis] = mid + a.keep * (p[axis] - mid) + amp * field
                line = "v {:.6f} {:.6f} {:.6f}".format(*q)
                line += "".join(" " + t for t in toks[4:]) + "\n"
            out.write(line)


if __name__ == "__main__":
    main()
