"""Shared parts of the per-simulator drivers in scripts/sims (MuJoCo, Newton).

Every driver simulates a cloth for a fixed simulated time ``T`` at a time step ``dt`` (so
``round(T / dt)`` steps), optionally coupled to ``untangle serve`` through the Python client
(``pip install -e clients/python``), and prints, with ``--json``, one JSON object per frame the
daemon analysed (``{"frame": i, "intersecting_pairs": p, ...}``) and a final summary object
(``{"summary": true, ...}``), like ``untangle mock --json``. scripts/convergence_matrix.py reads
that stream.

Baseline (``--no-untangle``): the same run with the daemon's corrections and flags ignored; the
daemon still counts the intersecting pairs, but only every ``--probe-every`` frames (and the last
frame), which is all the baseline needs (its final pairs) and keeps it cheap.
``--no-daemon``: no daemon at all; the pairs are counted by :func:`count_intersecting_pairs`
(a small numpy stand-in, used while developing the scenes).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from typing import Any, Dict, List, Optional

import numpy as np


def add_common_args(p: argparse.ArgumentParser) -> None:
    """The options every driver takes."""
    p.add_argument("--session", default="bench", help="session of `untangle serve`")
    p.add_argument("--mass", type=float, default=0.001, help="vertex mass in kg (default 1 g)")
    p.add_argument("--dt", type=float, default=0.002, help="time step in seconds (default 2 ms)")
    p.add_argument(
        "--time", type=float, default=2.5, help="simulated seconds (steps = time / dt; default 2.5)"
    )
    p.add_argument("--steps", type=int, default=0, help="steps (overrides --time)")
    p.add_argument("--size", type=int, default=0, help="vertices along a side (0: the scene's)")
    p.add_argument("--scene", default="ballbox", help="ballbox (ball and box) or ball")
    p.add_argument(
        "--no-untangle", action="store_true", help="ignore corrections and flags (the baseline)"
    )
    p.add_argument(
        "--no-daemon", action="store_true", help="no daemon: count pairs with a numpy stand-in"
    )
    p.add_argument(
        "--probe-every",
        type=int,
        default=0,
        help="with --no-untangle/--no-daemon: analyse only every N-th frame and the last "
        "(0: about 50 probes per run)",
    )
    p.add_argument("--json", action="store_true", help="JSON lines per frame and a summary")
    p.add_argument("--every", type=int, default=0, help="text mode: print every N frames")
    p.add_argument("--timeout", type=float, default=10.0, help="seconds to wait for each answer")


def steps_of(args: argparse.Namespace) -> int:
    """Steps of the run: --steps, else round(--time / --dt)."""
    return args.steps if args.steps > 0 else max(1, int(round(args.time / args.dt)))


def grid_mesh(n: int) -> tuple:
    """An n x n vertex grid: (triangles (T, 3), uv (V, 2) in [0, 1]^2), vertex i = (row, col)
    = (i // n, i % n), counter-clockwise in uv."""
    idx = np.arange(n * n).reshape(n, n)
    a, b, c, d = idx[:-1, :-1], idx[:-1, 1:], idx[1:, :-1], idx[1:, 1:]
    tris = np.concatenate(
        [np.stack([a, b, d], -1).reshape(-1, 3), np.stack([a, d, c], -1).reshape(-1, 3)]
    )
    g = np.linspace(0.0, 1.0, n)
    uv = np.stack(np.meshgrid(g, g, indexing="xy"), -1).reshape(-1, 2)  # uv[i] = (col, row)
    return tris.astype(np.int64), uv


def orient_ccw(triangles: np.ndarray, uv: np.ndarray) -> np.ndarray:
    """``triangles`` with every triangle made counter-clockwise in uv."""
    t = np.array(triangles, dtype=np.int64, copy=True)
    a, b, c = (uv[t[:, k]] for k in range(3))
    cross = (b - a)[:, 0] * (c - a)[:, 1] - (b - a)[:, 1] * (c - a)[:, 0]
    flip = cross < 0
    t[flip] = t[flip][:, [0, 2, 1]]
    return t


def count_intersecting_pairs(p: np.ndarray, tris: np.ndarray) -> int:
    """Triangle pairs sharing no vertex that intersect (an edge of one crosses the other).

    A development stand-in for the daemon's exact count (it skips vertex-sharing pairs and
    decides in floating point).
    """
    p = np.asarray(p, dtype=np.float64)
    tp = p[tris]  # (T, 3, 3)
    lo, hi = tp.min(1), tp.max(1)
    nt = len(tris)
    ov = np.ones((nt, nt), dtype=bool)
    for k in range(3):
        ov &= (lo[:, None, k] <= hi[None, :, k]) & (lo[None, :, k] <= hi[:, None, k])
    i, j = np.nonzero(np.triu(ov, 1))
    if len(i) == 0:
        return 0
    share = (tris[i][:, :, None] == tris[j][:, None, :]).any((1, 2))
    i, j = i[~share], j[~share]
    hit = np.zeros(len(i), dtype=bool)
    for s, t in ((i, j), (j, i)):
        a, b, c = tp[t, 0], tp[t, 1], tp[t, 2]
        n = np.cross(b - a, c - a)
        for e0, e1 in ((0, 1), (1, 2), (2, 0)):
            q0, q1 = tp[s, e0], tp[s, e1]
            d0 = ((q0 - a) * n).sum(1)
            d1 = ((q1 - a) * n).sum(1)
            cross = (d0 * d1) < 0
            w = np.where(cross, d0 / np.where(cross, d0 - d1, 1.0), 0.0)
            x = q0 + w[:, None] * (q1 - q0)
            inside = np.ones(len(s), dtype=bool)
            for u, v in ((a, b), (b, c), (c, a)):
                inside &= (np.cross(v - u, x - u) * n).sum(1) >= 0
            hit |= cross & inside
    return int(hit.sum())


class Coupling:
    """The daemon side of a driver: connect, send the mesh, step, collect pairs, summarise."""

    def __init__(
        self,
        args: argparse.Namespace,
        triangles: np.ndarray,
        uv: np.ndarray,
        masses: Any,
        dt: float,
        thickness: Optional[float],
        sim: str,
        extra: Optional[Dict[str, Any]] = None,
        self_contact: str = "simulator",
    ) -> None:
        """``self_contact``: ``"daemon"`` when the simulator's own self-collision is never on
        (the daemon then also keeps the layers apart), else ``"simulator"``."""
        self.args = args
        self.sim = sim
        self.triangles = triangles
        self.nv = len(uv)
        self.dt = dt
        self.steps = steps_of(args)
        self.untangle = not args.no_untangle and not args.no_daemon
        probe = args.probe_every if args.probe_every > 0 else max(1, self.steps // 50)
        self.probe = 1 if self.untangle else probe
        self.history: List[tuple] = []  # (frame, pairs)
        self.extra = {**(extra or {}), "self_contact": self_contact}
        self.client = None
        self.bad = 0
        self.nonfinite = False
        self.max_step = 0.0
        self.units = None
        self.t0 = time.perf_counter()
        if not args.no_daemon:
            import untangle_client as uc

            self.client = uc.Client(
                session=args.session, timeout=args.timeout, expected_vertices=self.nv
            )
            self.client.set_mesh(
                triangles, uv, mass=masses, dt=dt, thickness=thickness, self_contact=self_contact
            )

    def close(self) -> None:
        if self.client is not None:
            self.client.close()
            self.client = None

    def wants(self, frame: int) -> bool:
        """Whether this frame goes to the daemon (always when coupled; probes otherwise)."""
        return self.untangle or frame % self.probe == 0 or frame == self.steps - 1

    def step(self, frame: int, positions: np.ndarray) -> Optional[Any]:
        """Analyses ``positions`` (if this frame is probed); returns the StepResult when the
        corrections are to be applied, else None."""
        if not self.wants(frame):
            return None
        if not np.isfinite(positions).all():
            self.nonfinite = True
            self._record(frame, -1, {})
            return None
        if self.client is None:
            pairs = count_intersecting_pairs(positions, self.triangles)
            self._record(frame, pairs, {})
            return None
        r = self.client.step(positions, frame=frame, dt=self.dt)
        if not r.ok:
            self.bad += 1
            self._record(frame, -1, {"status": r.status, "reason": r.reason})
            return None
        rep = r.report
        self.units = rep.get("units")
        self.max_step = max(self.max_step, float(rep.get("max_step", 0.0)))
        self._record(
            frame,
            rep["intersecting_pairs"],
            {
                "flagged": rep.get("flagged_vertices", 0),
                "max_step": round(float(rep.get("max_step", 0.0)), 4),
                "units": rep.get("units"),
            },
        )
        return r if self.untangle else None

    def _record(self, frame: int, pairs: int, more: Dict[str, Any]) -> None:
        self.history.append((frame, pairs))
        a = self.args
        if a.json:
            print(json.dumps({"frame": frame, "intersecting_pairs": pairs, **more}), flush=True)
        elif a.every and (frame % a.every == 0 or frame == self.steps - 1):
            print(f"frame {frame:6d}  intersecting_pairs {pairs:5d}  {more}", flush=True)

    def summary(self, **more: Any) -> Dict[str, Any]:
        """The summary object (printed as JSON with --json, as text otherwise)."""
        h = [(f, p) for f, p in self.history]
        pairs = [p for _, p in h]
        valid = [p for p in pairs if p >= 0]
        final = pairs[-1] if pairs else -1
        last_nonzero = max((f for f, p in h if p != 0), default=-1)
        first_zero = next((f for f, p in h if p == 0), None)
        s = {
            "summary": True,
            "sim": self.sim,
            "untangle": self.untangle,
            "frames": self.steps,
            "dt": self.dt,
            "analysed": len(h),
            "peak_pairs": max(valid) if valid else -1,
            "final_pairs": final,
            "first_zero_frame": first_zero,
            "last_nonzero_frame": last_nonzero,
            "bad_answers": self.bad,
            "non_finite": self.nonfinite,
            "units": self.units,
            "max_step": round(self.max_step, 4),
            "wall_s": round(time.perf_counter() - self.t0, 2),
            **self.extra,
            **more,
        }
        if self.args.json:
            print(json.dumps(s), flush=True)
        else:
            print(
                "summary "
                + " ".join(f"{k} {v}" for k, v in s.items() if k != "summary"),
                flush=True,
            )
        return s


def finite_or_stop(x: np.ndarray) -> bool:
    """Whether every entry is finite."""
    return bool(np.isfinite(x).all())


def main_guard(fn) -> int:
    """Runs ``fn()``; connection errors print one line and exit 1."""
    try:
        fn()
    except (TimeoutError, RuntimeError, ValueError) as e:
        print(f"error: {type(e).__name__}: {e}", file=sys.stderr)
        return 1
    return 0


__all__ = [
    "add_common_args",
    "steps_of",
    "grid_mesh",
    "orient_ccw",
    "count_intersecting_pairs",
    "Coupling",
    "main_guard",
    "math",
]
