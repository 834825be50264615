#!/usr/bin/env python3
"""The MuJoCo drape example (clients/python/examples/mujoco_drape.py) against `untangle serve`
with each of several `[response]` settings: the measurement behind RELIABILITY.md's overshoot
table (section "Mock convergence").

Usage: scripts/mujoco_response_sweep.py [path/to/untangle] [--steps 2000] [--trace N]
                                        [--set 'overshoot = 0.15' ...]
Each `--set` is one run, its text the daemon's `[response]` table (TOML lines separated by `;`;
an empty string: the defaults; no `--set`: one run with the defaults). Prints per run the peak
and final intersecting pairs, the last tangled step, how many of the last 100 steps are tangled
and whether the pytest criterion (every one of the last 100 steps clean) holds; `--trace N` also
prints pairs, flagged vertices, the largest force and vertex speeds every N steps. Needs the
Python client and mujoco installed (`scripts/test_clients.sh` installs both).
"""
import argparse
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import mujoco
import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "clients" / "python" / "examples"))

import mujoco_drape  # noqa: E402
import untangle_client as uc  # noqa: E402


def start_daemon(exe: str, session: str, config: Path) -> subprocess.Popen:
    proc = subprocess.Popen(
        [exe, "serve", "--session", session, "--config", str(config)],
        stdin=subprocess.DEVNULL,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        env={**os.environ, "RUST_LOG": "warn"},
    )
    deadline = time.monotonic() + 20
    while True:
        if proc.poll() is not None:
            err = proc.stderr.read().decode(errors="replace") if proc.stderr else ""
            raise RuntimeError(f"`untangle serve` exited with {proc.returncode}: {err}")
        try:
            uc.Client(session=session, timeout=0.2).close()
            return proc
        except TimeoutError:
            if time.monotonic() > deadline:
                proc.kill()
                raise RuntimeError("`untangle serve` did not open its services in time")


def run(session: str, steps: int, trace: int) -> list:
    """mujoco_drape.run's loop (same model, coupling and repulsion), with the trace numbers."""
    model = mujoco_drape.build_model()
    data = mujoco.MjData(model)
    cloth = mujoco_drape.FlexCloth(model, data)
    vertex_mass = float(model.body_mass[cloth.bodies].mean())
    uv = cloth.uv[cloth.triangles]
    edge = float(np.linalg.norm(uv[:, 0] - uv[:, 1], axis=1).min())
    repel = mujoco_drape.Repulsion(cloth, 0.6 * edge, 20.0, vertex_mass * 9.81)
    pairs = []
    with uc.Client(session=session, timeout=5.0, expected_vertices=cloth.vnum) as client:
        client.set_mesh(cloth.triangles, cloth.uv)
        prev = cloth.positions().copy()
        for step in range(steps):
            r = client.step(cloth.positions(), frame=step)
            if not r.ok:
                raise RuntimeError(f"step {step}: the daemon answered {r.status}: {r.reason}")
            pairs.append(r.report["intersecting_pairs"])
            pos = cloth.positions().copy()
            flagged = r.flags != 0
            if trace and step % trace == 0:
                speed = np.linalg.norm(pos - prev, axis=1) / model.opt.timestep
                print(
                    f"  step {step:5d} pairs {pairs[-1]:5d} flagged {int(flagged.sum()):4d} "
                    f"max|f| {float(np.linalg.norm(r.forces, axis=1).max()):7.2f} "
                    f"median speed {float(np.median(speed)):6.2f} max speed {float(speed.max()):7.2f}"
                )
            prev = pos
            cloth.apply_forces(r.forces + repel.forces(pos, flagged))
            mujoco.mj_step(model, data)
    return pairs


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("untangle", nargs="?", default=str(REPO / "target" / "release" / "untangle"))
    p.add_argument("--steps", type=int, default=2000)
    p.add_argument("--trace", type=int, default=0)
    p.add_argument("--set", action="append", dest="settings")
    args = p.parse_args()
    if args.steps < 100:
        p.error("--steps must be at least 100")
    for i, text in enumerate(args.settings or [""]):
        session = f"mjsweep-{os.getpid()}-{i}"
        with tempfile.TemporaryDirectory() as tmp:
            config = Path(tmp) / "serve.toml"
            config.write_text("[response]\n" + text.replace(";", "\n") + "\n")
            daemon = start_daemon(args.untangle, session, config)
            try:
                print(f"[response] {text or '(defaults)'}", flush=True)
                pairs = run(session, args.steps, args.trace)
            finally:
                daemon.send_signal(signal.SIGTERM)
                daemon.wait(timeout=10)
        tangled = [s for s, n in enumerate(pairs) if n]
        tail = sum(1 for n in pairs[-100:] if n)
        print(
            f"  peak {max(pairs)} final {pairs[-1]} last tangled step "
            f"{tangled[-1] if tangled else -1} tangled of the last 100: {tail} "
            f"{'passes' if tail == 0 and tangled else 'fails'}",
            flush=True,
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
