"""A MuJoCo cloth dropped onto a ball, kept untangled by the untangle sidecar.

The cloth is a 2D ``flexcomp`` grid created with ``selfcollide="none"``: MuJoCo does not stop it
from passing through itself, so when it drapes over the ball and folds onto the floor it
tangles. The script declares the vertex masses (``body_mass`` of each flex vertex body) and the
time step (``opt.timestep``) with the mesh, so the daemon answers in physical units; every step
it sends the flex vertex positions and adds the returned forces, as sent, to the vertex bodies
through ``xfrc_applied``. It prints the intersecting triangle pairs over time. With MuJoCo's
self-collision never on (``--selfcollide off``, the default) it declares
``self_contact="daemon"``: the daemon also keeps the cloth's layers apart.

``--selfcollide after`` switches MuJoCo's own flex self-collision on at step
``--selfcollide-step`` (default 400, 0.8 s simulated: the fold has landed and the cloth is
tangled; ``tangled``: at the first step whose frame has intersecting pairs). From then on the script honours the daemon's flags the way PROTOCOL.md asks of a
simulator with per-pair contact: every cloth-cloth contact one of whose six vertices is flagged
is dropped for that step (its constraint rows get no force), and the cloth's thickness (twice
the flex radius) is declared with the mesh. Contacts with the ball and the floor are kept.

    Terminal 1:  untangle serve --session demo
    Terminal 2:  python clients/python/examples/mujoco_drape.py --session demo
                 python clients/python/examples/mujoco_drape.py --no-untangle   # baseline
                 python clients/python/examples/mujoco_drape.py --selfcollide after

The last line is ``summary peak_pairs P final_pairs F steps N untangle on|off``; the exit code
is 0 when the run finished (1 on a connection error).
"""

from __future__ import annotations

import argparse
import sys
import time
from typing import List, NamedTuple, Optional, Tuple

import mujoco
import numpy as np

import untangle_client as uc

SELFCOLLIDE_STEP = 400
"""Default step at which ``selfcollide="after"`` switches MuJoCo's flex self-collision on."""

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
    mass: float = 0.3,
) -> mujoco.MjModel:
    """The scene: an n x n cloth of side ``size`` at ``height`` above a ball on the floor.

    The cloth is off-centre and turned, so it slides off the ball and folds onto itself.
    ``ball_z`` lifts the ball's centre (default: the ball rests on the floor); ``damping`` is
    the flex edges' damping; ``mass`` is the cloth's total mass in kg (shared by its vertices).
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
        mass=mass,
    )
    return mujoco.MjModel.from_xml_string(xml)


class FlexCloth:
    """The flex's mesh, masses and thickness as untangle wants them, and its vertex bodies."""

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, flex: int = 0) -> None:
        if model.flex_dim[flex] != 2:
            raise ValueError("the cloth must be a 2D flex (triangles)")
        self.model, self.data, self.flex = model, data, flex
        self.vadr = int(model.flex_vertadr[flex])
        self.vnum = int(model.flex_vertnum[flex])
        eadr = int(model.flex_elemdataadr[flex])
        enum = int(model.flex_elemnum[flex])
        # The flex's own elements (vertex indices local to the flex), for its contacts.
        self.elements = model.flex_elem[eadr : eadr + 3 * enum].reshape(enum, 3).astype(np.int64)
        self.triangles = self.elements.copy()
        mujoco.mj_forward(model, data)
        rest = self.positions()
        # The flat rest grid is the uv domain: its two in-plane axes.
        centred = rest - rest.mean(axis=0)
        _, _, axes = np.linalg.svd(centred, full_matrices=False)
        self.uv = centred @ axes[:2].T
        self._orient()
        self.bodies = model.flex_vertbodyid[self.vadr : self.vadr + self.vnum].astype(np.int64)
        self.masses = model.body_mass[self.bodies].astype(np.float64)
        """(V,) the mass of each vertex (its body's), kg."""
        self.thickness = 2.0 * float(model.flex_radius[flex])
        """Distance MuJoCo keeps between two cloth elements when self-collision is on."""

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

    @property
    def self_collision(self) -> bool:
        """Whether MuJoCo's flex self-collision is on (it can be switched at run time)."""
        return int(self.model.flex_selfcollide[self.flex]) != int(mujoco.mjtFlexSelf.mjFLEXSELF_NONE)

    @self_collision.setter
    def self_collision(self, on: bool) -> None:
        mode = mujoco.mjtFlexSelf.mjFLEXSELF_AUTO if on else mujoco.mjtFlexSelf.mjFLEXSELF_NONE
        self.model.flex_selfcollide[self.flex] = int(mode)

    def self_contact_rows(self, flagged: np.ndarray) -> np.ndarray:
        """Constraint rows (``efc_*`` indices) of this step's cloth-cloth contacts that touch a
        ``flagged`` vertex: any vertex of either side's element (or the side's vertex, for a
        vertex contact). Call between ``mj_step1`` and ``mj_step2``."""
        d, n = self.data, self.data.ncon
        c = d.contact
        own = (c.flex[:n, 0] == self.flex) & (c.flex[:n, 1] == self.flex) & (c.efc_address[:n] >= 0)
        idx = np.flatnonzero(own)
        touches = np.zeros(len(idx), dtype=bool)
        for side in (0, 1):  # element and vertex ids are the flex's own
            elem, vert = c.elem[idx, side], c.vert[idx, side]
            e = elem >= 0
            touches[e] |= flagged[self.elements[elem[e]]].any(axis=1)
            v = ~e & (vert >= 0)
            touches[v] |= flagged[vert[v]]
        idx = idx[touches]
        if len(idx) == 0:
            return np.zeros(0, dtype=np.int64)
        dim = c.dim[idx]
        pyramidal = self.model.opt.cone == mujoco.mjtCone.mjCONE_PYRAMIDAL
        count = np.where(pyramidal & (dim > 1), 2 * (dim - 1), dim)  # rows of each contact
        start = c.efc_address[idx]
        return np.repeat(start - np.cumsum(count) + count, count) + np.arange(count.sum())

    def step(self, flagged: Optional[np.ndarray]) -> None:
        """One ``mj_step``; with self-collision on, the contacts touching ``flagged`` vertices
        are dropped for this step (their constraint rows carry no force)."""
        if flagged is None or not flagged.any() or not self.self_collision:
            mujoco.mj_step(self.model, self.data)
            return
        mujoco.mj_step1(self.model, self.data)
        rows = self.self_contact_rows(flagged)
        if len(rows):
            self.data.efc_D[rows] = 0.0
        mujoco.mj_step2(self.model, self.data)


class Frame(NamedTuple):
    """What one step of :func:`run` saw."""

    step: int
    pairs: int
    """Intersecting triangle pairs the daemon found."""
    units: str
    """``"physical"`` or ``"response"``: what the corrections were measured in."""
    ccd_off: int
    """Vertices the daemon flagged."""
    self_collision: bool
    """Whether MuJoCo's flex self-collision was on in this step."""


def run(
    session: str,
    steps: int,
    untangle: bool,
    selfcollide: str = "off",
    selfcollide_step: Optional[int] = SELFCOLLIDE_STEP,
    timeout: float = 5.0,
    report_every: int = 50,
    quiet: bool = False,
    model: Optional[mujoco.MjModel] = None,
) -> List[Frame]:
    """Simulates ``steps`` steps; returns what every step saw.

    With ``untangle`` False the daemon's forces and flags are not used (the positions are still
    analysed, so the baseline's intersections are counted the same way). ``selfcollide`` is
    ``"off"`` (MuJoCo's flex self-collision never on) or ``"after"`` (on from step
    ``selfcollide_step``, or with ``None`` from the first step whose frame has intersecting
    pairs).
    """
    if selfcollide not in ("off", "after"):
        raise ValueError(f"selfcollide must be 'off' or 'after', not {selfcollide!r}")
    model = model if model is not None else build_model()
    data = mujoco.MjData(model)
    cloth = FlexCloth(model, data)
    cloth.self_collision = False
    thickness = cloth.thickness if selfcollide == "after" else None
    self_contact = "simulator" if selfcollide == "after" else "daemon"
    history: List[Frame] = []
    with uc.Client(session=session, timeout=timeout, expected_vertices=cloth.vnum) as client:
        client.set_mesh(
            cloth.triangles,
            cloth.uv,
            mass=cloth.masses,
            dt=float(model.opt.timestep),
            thickness=thickness,
            self_contact=self_contact,
        )
        t0 = time.perf_counter()
        for step in range(steps):
            r = client.step(cloth.positions(), frame=step)
            if not r.ok:
                raise RuntimeError(f"step {step}: the daemon answered {r.status}: {r.reason}")
            pairs = r.report["intersecting_pairs"]
            if selfcollide == "after" and not cloth.self_collision:
                due = step >= selfcollide_step if selfcollide_step is not None else pairs > 0
                cloth.self_collision = due
            flagged = r.flags != 0
            history.append(
                Frame(step, pairs, r.report["units"], int(flagged.sum()), cloth.self_collision)
            )
            if untangle:
                cloth.apply_forces(r.forces)
                cloth.step(flagged)
            else:
                cloth.step(None)
            if not quiet and (step % report_every == 0 or step == steps - 1):
                counts = {k: v for k, v in r.report["path_counts"].items() if v}
                print(
                    f"step {step:5d}  t={data.time:6.3f}s  intersecting_pairs {pairs:5d}  "
                    f"paths {counts or '-'}  ccd_off {int(flagged.sum()):4d}  "
                    f"max|f| {float(np.abs(r.forces).max()):.3g}  "
                    f"max_step {r.report['max_step']:.3g}  {r.report['units']}"
                    f"{'  selfcollide' if cloth.self_collision else ''}",
                    flush=True,
                )
        if not quiet:
            wall = time.perf_counter() - t0
            print(f"{steps} steps in {wall:.2f} s ({1e3 * wall / max(steps, 1):.2f} ms/step)")
    return history


def _switch_step(text: str) -> Optional[int]:
    """``--selfcollide-step``: a step number, or ``tangled`` (``None``)."""
    if text == "tangled":
        return None
    step = int(text)
    if step < 0:
        raise argparse.ArgumentTypeError("a step number >= 0, or `tangled`")
    return step


def main(argv: Optional[List[str]] = None) -> int:
    """Command line: ``--session``, ``--steps``, ``--no-untangle``, ``--selfcollide``."""
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--session", default="demo", help="session of `untangle serve` (default demo)")
    p.add_argument("--steps", type=int, default=2000, help="simulation steps (default 2000)")
    p.add_argument("--no-untangle", action="store_true", help="do not apply the forces (baseline)")
    p.add_argument(
        "--selfcollide",
        choices=["off", "after"],
        default="off",
        help="MuJoCo's flex self-collision: never on (default), or on from --selfcollide-step",
    )
    p.add_argument(
        "--selfcollide-step",
        type=_switch_step,
        default=SELFCOLLIDE_STEP,
        help="step at which --selfcollide after switches it on, or `tangled`: the first step "
        f"with intersecting pairs (default {SELFCOLLIDE_STEP})",
    )
    p.add_argument("--timeout", type=float, default=5.0, help="seconds to wait for each answer")
    p.add_argument("--every", type=int, default=50, help="print every N steps")
    args = p.parse_args(argv)
    if args.steps <= 0:
        p.error("--steps must be positive")
    try:
        history = run(
            args.session,
            args.steps,
            untangle=not args.no_untangle,
            selfcollide=args.selfcollide,
            selfcollide_step=args.selfcollide_step,
            timeout=args.timeout,
            report_every=max(1, args.every),
        )
    except (TimeoutError, uc.UntangleError, RuntimeError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 1
    peak = max(f.pairs for f in history)
    print(
        f"summary peak_pairs {peak} final_pairs {history[-1].pairs} steps {len(history)} "
        f"untangle {'off' if args.no_untangle else 'on'}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
