#!/usr/bin/env python3
"""Tangle a garment by pushing a round patch of it through another part, keeping every other line.

Every vertex within `--radius` of `--centre` (x y z) moves by `--shift` (x y z), in full at the
centre and blended smoothly to nothing at the radius, so the patch passes through the cloth in
front of it while the garment stays one piece. Only `v` lines change, so the output is the
input (materials, groups, normals, uvs, faces) with a patch moved.

Usage: garment_tangle.py IN.obj OUT.obj --centre X Y Z --radius R --shift DX DY DZ
"""

import argparse
import math


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("input")
    ap.add_argument("output")
    ap.add_argument("--centre", type=float, nargs=3, required=True)
    ap.add_argument("--radius", type=float, required=True)
    ap.add_argument("--shift", type=float, nargs=3, required=True)
    a = ap.parse_args()
    with open(a.input) as f, open(a.output, "w") as out:
        for line in f:
            if line.startswith("v "):
                p = [float(t) for t in line.split()[1:4]]
                r = math.dist(p, a.centre) / a.radius
                if r < 1.0:
                    w = 1.0 - r * r * (3.0 - 2.0 * r)
                    p = [x + w * d for x, d in zip(p, a.shift)]
                    line = "v {:.6f} {:.6f} {:.6f}\n".format(*p)
            out.write(line)


if __name__ == "__main__":
    main()
