"""Running the `untangle` binary from the check scripts: build a scene, analyse a mesh."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys

# Every built-in scene; `degenerate` ones have exact contacts (edge on edge, coplanar faces),
# where the answer depends on each implementation's tie-breaking rule.
SCENES = [
    ("default", False),
    ("folded_flap_through", False),
    ("flap_edge_dip", False),
    ("slotted_cards", False),
    ("crease_bli", False),
    ("cone", False),
    ("fold_through_itself", False),
    ("crease_eight", False),
    ("crease_cross", False),
    ("tangled_sheet", False),
    ("flat_floor", False),
    ("two_layers_same_grid", True),
]


def find_binary(explicit: str | None) -> str:
    """The `untangle` binary: --untangle, $UNTANGLE, target/release, or PATH."""
    if explicit:
        return explicit
    if os.environ.get("UNTANGLE"):
        return os.environ["UNTANGLE"]
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    target = os.environ.get("CARGO_TARGET_DIR", os.path.join(root, "target"))
    for cand in (os.path.join(target, "release", "untangle"), os.path.join(target, "debug", "untangle")):
        if os.path.exists(cand):
            return cand
    found = shutil.which("untangle")
    if found:
        return found
    sys.exit("untangle binary not found: build it (cargo build --release) or pass --untangle PATH")


def run(cmd: list[str]) -> str:
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode != 0:
        raise RuntimeError(f"`{' '.join(cmd)}` exited with {p.returncode}: {p.stderr.strip()}")
    return p.stdout


def write_scene(binary: str, name: str, path: str, size: int | None = None) -> None:
    cmd = [binary, "scene", name, "-o", path]
    if size is not None:
        cmd += ["--size", str(size)]
    run(cmd)


def analyze(binary: str, path: str) -> dict:
    return json.loads(run([binary, "analyze", path, "--json"]))


# Small non-degenerate scenes that random tangles are made from: (name, size).
RANDOM_BASES = [
    ("folded_flap_through", 16),
    ("flap_edge_dip", 16),
    ("tangled_sheet", 36),
    ("crease_eight", 8),
    ("fold_through_itself", 10),
    ("slotted_cards", 6),
    ("crease_bli", 10),
]


def random_tangles(binary: str, directory: str, count: int, seed: int = 1) -> list[str]:
    """`count` OBJ files: built-in scenes with every vertex moved at random (seeded), so that
    they are tangled in ways nobody designed. Returns their paths."""
    import numpy as np

    rng = np.random.default_rng(seed)
    out = []
    for k in range(count):
        name, size = RANDOM_BASES[k % len(RANDOM_BASES)]
        src = os.path.join(directory, f"base_{name}.obj")
        if not os.path.exists(src):
            write_scene(binary, name, src, size)
        lines = open(src).read().splitlines()
        verts = [i for i, line in enumerate(lines) if line.startswith("v ")]
        pos = np.array([[float(x) for x in lines[i].split()[1:4]] for i in verts])
        span = float(np.ptp(pos, axis=0).max())
        amp = span * rng.choice([0.01, 0.03, 0.06])
        pos = pos + rng.uniform(-amp, amp, size=pos.shape)
        for i, p in zip(verts, pos):
            lines[i] = "v {!r} {!r} {!r}".format(*map(float, p))
        path = os.path.join(directory, f"random_{k:03}_{name}.obj")
        with open(path, "w") as f:
            f.write("\n".join(lines) + "\n")
        out.append(path)
    return out
