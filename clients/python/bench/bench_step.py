"""Benchmark: the Python client's `step` overhead, analysis excluded.

Starts `untangle serve --no-analysis` (zero corrections, so the daemon's time is its own
receive/validate/publish only), sends a flat grid mesh, and times `Client.step` at each size.
Prints a table; the columns are medians (and p90 of the step) over `--frames` frames:

- step: wall time of `Client.step` (publish + wait + result copy), ms
- daemon: the daemon's own time for the frame (`timings_ms.daemon_total`), ms
- client: step - daemon: the Python client's overhead plus the two wake-ups, ms

    python clients/python/bench/bench_step.py            # sizes 1k 10k 100k
    UNTANGLE_BIN=path/to/untangle python clients/python/bench/bench_step.py --sizes 100000

The target is a client step of at most 2 ms median at 100k vertices.
"""

from __future__ import annotations

import argparse
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

import untangle_client as uc

REPO = Path(__file__).resolve().parents[3]


def default_bin() -> Path:
    env = os.environ.get("UNTANGLE_BIN")
    if env:
        return Path(env)
    return Path(os.environ.get("CARGO_TARGET_DIR", REPO / "target")) / "release" / "untangle"


def grid(n: int):
    xs = np.linspace(0.0, 1.0, n)
    X, Y = np.meshgrid(xs, xs)
    uv = np.stack([X.ravel(), Y.ravel()], axis=1)
    j, i = np.mgrid[0 : n - 1, 0 : n - 1]
    a = (j * n + i).ravel()
    tris = np.concatenate([np.stack([a, a + 1, a + n + 1], 1), np.stack([a, a + n + 1, a + n], 1)])
    return tris, uv


def main() -> int:
    p = argparse.ArgumentParser(description="Python step overhead at several mesh sizes")
    p.add_argument("--bin", type=Path, default=default_bin(), help="the untangle binary")
    p.add_argument("--sizes", type=int, nargs="+", default=[1_000, 10_000, 100_000])
    p.add_argument("--frames", type=int, default=200)
    p.add_argument("--dtype", choices=["float32", "float64"], default="float64")
    args = p.parse_args()
    session = f"bench-{os.getpid()}"
    daemon = subprocess.Popen(
        [str(args.bin), "serve", "--session", session, "--no-analysis"],
        stdin=subprocess.DEVNULL,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        env={**os.environ, "RUST_LOG": "warn"},
    )
    try:
        print(f"# {sys.executable} {' '.join(sys.argv)}  (positions {args.dtype}, daemon --no-analysis)")
        print("| vertices | step median ms | step p90 ms | daemon median ms | client overhead median ms |")
        print("|---:|---:|---:|---:|---:|")
        with uc.Client(session=session, timeout=20.0, expected_vertices=max(args.sizes)) as c:
            for target in args.sizes:
                n = max(2, int(round(np.sqrt(target))))
                tris, uv = grid(n)
                c.set_mesh(tris, uv)
                rng = np.random.default_rng(1)
                pos = np.column_stack([uv, np.zeros(len(uv))]).astype(args.dtype)
                steps, daemon_ms = [], []
                for f in range(args.frames + 10):
                    pos[:, 2] = rng.standard_normal() * 1e-3
                    t0 = time.perf_counter()
                    r = c.step(pos, frame=f)
                    dt = (time.perf_counter() - t0) * 1e3
                    if r.status != "ok":
                        raise SystemExit(f"frame {f}: {r.status}: {r.reason}")
                    if f >= 10:  # warm-up: shared-memory segments grow on the first frames
                        steps.append(dt)
                        daemon_ms.append(r.report["timings_ms"]["daemon_total"])
                s, d = np.array(steps), np.array(daemon_ms)
                print(
                    f"| {len(uv)} | {np.median(s):.3f} | {np.percentile(s, 90):.3f} | "
                    f"{np.median(d):.3f} | {np.median(s - d):.3f} |",
                    flush=True,
                )
    finally:
        daemon.send_signal(signal.SIGTERM)
        daemon.wait(timeout=10)
    return 0


if __name__ == "__main__":
    sys.exit(main())
