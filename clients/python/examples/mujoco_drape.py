"""A MuJoCo cloth dropped onto a ball, kept untangled by the untangle sidecar.

The cloth is a 2D ``flexcomp`` grid with ``selfcollide="none"``: MuJoCo does not stop it from
passing through itself, so when it drapes over the ball and folds onto the floor it tangles.
Every step this script sends the flex vertex positions to ``untangle serve`` and applies the
returned forces to the vertex bodies through ``xfrc_applied``; it prints the intersecting
triangle pairs over time.

    Terminal 1:  untangle serve --session demo
    Terminal 2:  python clients/python/examples/mujoco_drape.py --session demo
                 python clients/python/examples/mujoco_drape.py --no-untangle   # baseline

The last line is ``summary peak_pairs P final_pairs F steps N untangle on|off``; the exit code
is 0 when the run finished (1 on a connection error).
"""

from __future__ import annotations

import argparse
import sys
import time
from typing import List, Optional, Tuple

import mujoco
import numpy as np

import untangle_client as uc

MODEL_XML = """
<mujoco model="untangle drape">
  <option timestep="{timestep}" integrator="implicitfast" gravity="0 0 -9.81"/>
  <visual><global offwidth="640" offheight="480"/></visual>
  <worldbody>
    <light pos="0 0 3" dir="0 0 -1"/>
    <geom name="floor" type="plane" size="2 2 0.1" rgba="0.6 0.6 0.6 1"/>
    <geom name="ball" type="sphere" size="{ball}" pos="0 0 {ball_z}" rgba="0.3 0.5 0.8 1"/>
    <flexcomp name="cloth" type="grid" count="{n} {n} 1" spacing="{h} {h} {h}"
              pos="{x0} {y0} {height}" euler="0 0 {yaw}" radius="0.004" dim="2" mass="{mass}">
      <edge equality="true" damping="{damping}"/>
      <contact selfcollide="none" condim="3" solref="0.004 1" friction="0.6"/>
    </flexcomp>
  </worldbody>
</mujoco>
"""


def build_model(
    n: int = 20,
    size: float = 1.0,
    height: float = 0.7,
    ball: float = 0.18,
    timestep: float = 0.002,
    offset: Tuple[float, float] = (0.12, 0.05),
    yaw: float = 20.0,
    ball_z: Optional[float] = None,
    damping: float = 0.002,
) -> mujoco.MjModel:
    """The scene: an n x n cloth of side ``size`` at ``height`` above a ball on the floor.

    The cloth is off-centre and turned, so it slides off the ball and folds onto itself.
    ``ball_z`` lifts the ball's centre (default: the ball rests on the floor); ``damping`` is
    the flex edges' damping.
    """
    xml = MODEL_XML.format(
        n=n,
        h=size / (n - 1),
        height=height,
        ball=ball,
        ball_z=ball if ball_z is None else ball_z,
        damping=damping,
        timestep=timestep,
        x0=offset[0],
        y0=offset[1],
        yaw=yaw,
        mass=0.3,
    )
    return mujoco.MjModel.from_xml_string(xml)


class FlexCloth:
    """The flex's mesh as untangle wants it, and its vertex bodies."""

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, flex: int = 0) -> None:
        if model.flex_dim[flex] != 2:
            raise ValueError("the cloth must be a 2D flex (triangles)")
        self.model, self.data = model, data
        self.vadr = int(model.flex_vertadr[flex])
        self.vnum = int(model.flex_vertnum[flex])
        eadr = int(model.flex_elemdataadr[flex])
        enum = int(model.flex_elemnum[flex])
        self.triangles = model.flex_elem[eadr : eadr + 3 * enum].reshape(enum, 3).astype(np.int64)
        mujoco.mj_forward(model, data)
        rest = self.positions()
        # The flat rest grid is the uv domain: its two in-plane axes.
        centred = rest - rest.mean(axis=0)
        _, _, axes = np.linalg.svd(centred, full_matrices=False)
        self.uv = centred @ axes[:2].T
        self._orient()
        self.bodies = model.flex_vertbodyid[self.vadr : self.vadr + self.vnum].astype(np.int64)

    def _orient(self) -> None:
        """Makes every triangle counter-clockwise in uv (the front is +normal of the uv plane)."""
        a, b, c = (self.uv[self.triangles[:, k]] for k in range(3))
        cross = (b - a)[:, 0] * (c - a)[:, 1] - (b - a)[:, 1] * (c - a)[:, 0]
        flip = cross < 0
        self.triangles[flip] = self.triangles[flip][:, [0, 2, 1]]

    def positions(self) -> np.ndarray:
        """(V, 3) current vertex positions (a view of MuJoCo's ``flexvert_xpos``)."""
        return self.data.flexvert_xpos[self.vadr : self.vadr + self.vnum]

    def apply_forces(self, forces: np.ndarray) -> None:
        """Sets each vertex body's external force (cleared when ``forces`` is zero)."""
        self.data.xfrc_applied[self.bodies, :3] = forces


class Repulsion:
    """A weak vertex/vertex repulsion: the stand-in for the simulator's own collision handling.

    The paper's coupling assumes a simulator that keeps cloth from passing through itself (CCD)
    except where the daemon's flags switch that off. MuJoCo's flex self-collision is off here
    (``selfcollide="none"``, so the cloth tangles at all), so this example pushes apart any two
    vertices closer than ``radius`` that are not mesh neighbours, with a force growing linearly
    to ``strength`` times a vertex's weight, and skips every vertex whose flag is nonzero.
    """

    def __init__(
        self, cloth: FlexCloth, radius: float, strength: float, vertex_weight: float
    ) -> None:
        self.radius = radius
        self.gain = strength * vertex_weight / radius
        v = cloth.vnum
        self.neighbour = np.eye(v, dtype=bool)
        for a, b in ((0, 1), (1, 2), (2, 0)):
            self.neighbour[cloth.triangles[:, a], cloth.triangles[:, b]] = True
            self.neighbour[cloth.triangles[:, b], cloth.triangles[:, a]] = True

    def forces(self, positions: np.ndarray, ccd_off: Optional[np.ndarray]) -> np.ndarray:
        """(V, 3) repulsion forces; vertices with ``ccd_off`` neither push nor are pushed."""
        p = np.asarray(positions, dtype=np.float64)
        sq = (p * p).sum(axis=1)
        d2 = sq[:, None] + sq[None, :] - 2.0 * (p @ p.T)
        close = (d2 < self.radius * self.radius) & ~self.neighbour
        if ccd_off is not None and ccd_off.any():
            close[ccd_off, :] = False
            close[:, ccd_off] = False
        i, j = np.nonzero(close)
        keep = i < j
        i, j = i[keep], j[keep]
        out = np.zeros_like(p)
        if len(i):
            delta = p[i] - p[j]
            dist = np.sqrt(np.maximum((delta * delta).sum(axis=1), 1e-18))
            f = (self.gain * (self.radius - dist) / dist)[:, None] * delta
            n = len(p)
            for k in range(3):
                out[:, k] = np.bincount(i, f[:, k], n) - np.bincount(j, f[:, k], n)
        return out


def run(
    session: str,
    steps: int,
    untangle: bool,
    timeout: float = 5.0,
    report_every: int = 50,
    force_scale: float = 1.0,
    quiet: bool = False,
    model: Optional[mujoco.MjModel] = None,
    repulsion: float = 20.0,
) -> List[Tuple[int, int]]:
    """Simulates ``steps`` steps; returns ``(step, intersecting pairs)`` for every step.

    With ``untangle`` False the daemon's forces and flags are not used (the positions are still
    analysed, so the baseline's intersections are counted the same way). ``repulsion`` is the
    strength of the :class:`Repulsion` in vertex weights (0: none).
    """
    model = model if model is not None else build_model()
    data = mujoco.MjData(model)
    cloth = FlexCloth(model, data)
    vertex_mass = float(model.body_mass[cloth.bodies].mean())
    edge = float(np.linalg.norm(cloth.uv[cloth.triangles[:, 0]] - cloth.uv[cloth.triangles[:, 1]], axis=1).min())
    repel = (
        Repulsion(cloth, 0.6 * edge, repulsion, vertex_mass * 9.81) if repulsion > 0 else None
    )
    history: List[Tuple[int, int]] = []
    with uc.Client(session=session, timeout=timeout, expected_vertices=cloth.vnum) as client:
        client.set_mesh(cloth.triangles, cloth.uv)
        t0 = time.perf_counter()
        for step in range(steps):
            r = client.step(cloth.positions(), frame=step)
            if not r.ok:
                raise RuntimeError(f"step {step}: the daemon answered {r.status}: {r.reason}")
            pairs = r.report["intersecting_pairs"]
            history.append((step, pairs))
            total = force_scale * r.forces if untangle else np.zeros((cloth.vnum, 3))
            if repel is not None:
                total = total + repel.forces(cloth.positions(), (r.flags != 0) if untangle else None)
            cloth.apply_forces(total)
            mujoco.mj_step(model, data)
            if not quiet and (step % report_every == 0 or step == steps - 1):
                counts = {k: v for k, v in r.report["path_counts"].items() if v}
                print(
                    f"step {step:5d}  t={data.time:6.3f}s  intersecting_pairs {pairs:5d}  "
                    f"paths {counts or '-'}  ccd_off {int((r.flags != 0).sum()):4d}  "
                    f"max|f| {float(np.abs(r.forces).max()):.3g}",
                    flush=True,
                )
        if not quiet:
            wall = time.perf_counter() - t0
            print(f"{steps} steps in {wall:.2f} s ({1e3 * wall / max(steps, 1):.2f} ms/step)")
    return history


def main(argv: Optional[List[str]] = None) -> int:
    """Command line: ``--session``, ``--steps``, ``--no-untangle``."""
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--session", default="demo", help="session of `untangle serve` (default demo)")
    p.add_argument("--steps", type=int, default=2000, help="simulation steps (default 2000)")
    p.add_argument("--no-untangle", action="store_true", help="do not apply the forces (baseline)")
    p.add_argument("--timeout", type=float, default=5.0, help="seconds to wait for each answer")
    p.add_argument("--every", type=int, default=50, help="print every N steps")
    p.add_argument(
        "--repulsion",
        type=float,
        default=20.0,
        help="vertex/vertex repulsion (the simulator's collision stand-in, off on flagged "
        "vertices), in vertex weights; 0 switches it off (default 20)",
    )
    p.add_argument(
        "--force-scale",
        type=float,
        default=1.0,
        help="multiply the daemon's forces by this before applying them (default 1)",
    )
    args = p.parse_args(argv)
    if args.steps <= 0:
        p.error("--steps must be positive")
    try:
        history = run(
            args.session,
            args.steps,
            untangle=not args.no_untangle,
            timeout=args.timeout,
            report_every=max(1, args.every),
            force_scale=args.force_scale,
            repulsion=args.repulsion,
        )
    except (TimeoutError, uc.UntangleError, RuntimeError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 1
    peak = max(p for _, p in history)
    print(
        f"summary peak_pairs {peak} final_pairs {history[-1][1]} steps {len(history)} "
        f"untangle {'off' if args.no_untangle else 'on'}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
