#!/usr/bin/env python3
"""A MuJoCo flex cloth (not the example's) coupled to ``untangle serve``: dropped on a ball and a
box (or a ball), its self-collision on after the drop or never.

``--scene ballbox`` (default): a 34 x 34 vertex ``flexcomp`` grid, 1 m square, dropped from 0.7 m
onto a ball and a box, off-centre and turned, with flex self-collision off during the drop, so
it falls through itself and tangles. ``--scene ball``: a 20 x 20 grid, 0.8 m, onto one ball.

``--selfcollide after`` switches ``m.flex_selfcollide`` on at ``--switch-time`` seconds (0.8 s:
the cloth has landed and tangled), in the coupled run and in its baseline alike; ``off`` keeps
it off (and declares ``self_contact="daemon"``: the daemon keeps the layers apart). Every vertex
body's mass is set to ``--mass`` (``m.body_mass[m.flex_vertbodyid]``, then
``mj_setConst``) and the time step to ``--dt`` (``m.opt.timestep``); both go to the daemon with
the mesh, and the forces are applied as sent (PROTOCOL.md *Units*, force-based integrator):
``d.xfrc_applied[vertex body, :3] = force`` for that one step.

Flags, per PROTOCOL.md *Contact per pair*: MuJoCo's flex self-collision has no per-vertex
switch (``contype``/``conaffinity`` and ``selfcollide`` are per flex, not per vertex; the
``mjcb_contactfilter`` callback only sees geom-geom pairs, not flex contacts). The closest
per-pair drop is done between ``mj_step1`` and ``mj_step2``: after collision detection and
constraint assembly, every cloth-cloth contact whose element (its three vertices) or vertex
on either side is flagged has its constraint rows' ``efc_D`` set to 0, so the solver gives it
no force for this step (the contact stays in ``d.contact`` but is inert). Contacts with the
ball, box and floor are kept. With self-collision off there is no cloth-cloth contact to drop.

    untangle serve --session mj &
    python scripts/sims/mujoco_cloth.py --session mj --selfcollide after --every 100
    python scripts/sims/mujoco_cloth.py --session mj --no-untangle --every 100   # baseline
    python scripts/sims/mujoco_cloth.py --no-daemon --every 100                  # no daemon

``--json`` prints one JSON object per analysed frame and a summary (see scripts/sims/common.py).
"""

from __future__ import annotations

import argparse
import os
import sys

import mujoco
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import common  # noqa: E402

SCENES = {
    "ballbox": dict(n=34, side=1.0, height=0.7, offset=(0.10, 0.04), yaw=20.0, box=True, ball=0.18),
    "ball": dict(n=20, side=0.8, height=0.6, offset=(0.12, 0.05), yaw=17.0, box=False, ball=0.15),
}

XML = """
<mujoco model="untangle bench cloth">
  <option timestep="{dt}" integrator="implicitfast" gravity="0 0 -9.81"/>
  <worldbody>
    <geom name="floor" type="plane" size="2 2 0.1"/>
    <geom name="ball" type="sphere" size="{ball}" pos="0 0 {ball}"/>
    {box}
    <flexcomp name="cloth" type="grid" count="{n} {n} 1" spacing="{h} {h} {h}"
              pos="{x0} {y0} {height}" euler="0 0 {yaw}" radius="{radius}" dim="2"
              mass="{total}">
      <edge equality="true" damping="{damping}"/>
      <contact selfcollide="none" condim="3" solref="0.004 1" friction="0.6"/>
    </flexcomp>
  </worldbody>
</mujoco>
"""
BOX = '<geom name="box" type="box" size="0.12 0.10 0.08" pos="0.32 0.22 0.08" euler="0 0 23"/>'


def build(args: argparse.Namespace):
    sc = SCENES[args.scene]
    n = args.size or sc["n"]
    xml = XML.format(
        dt=args.dt,
        ball=sc["ball"],
        box=BOX if sc["box"] else "",
        n=n,
        h=sc["side"] / (n - 1),
        x0=sc["offset"][0],
        y0=sc["offset"][1],
        height=sc["height"],
        yaw=sc["yaw"],
        radius=args.radius,
        total=args.mass * n * n,
        damping=args.damping,
    )
    m = mujoco.MjModel.from_xml_string(xml)
    d = mujoco.MjData(m)
    m.opt.timestep = args.dt
    vadr, vnum = int(m.flex_vertadr[0]), int(m.flex_vertnum[0])
    bodies = m.flex_vertbodyid[vadr : vadr + vnum].astype(np.int64)
    old = m.body_mass[bodies].copy()
    m.body_mass[bodies] = args.mass
    m.body_inertia[bodies] *= (args.mass / np.maximum(old, 1e-30))[:, None]
    mujoco.mj_setConst(m, d)
    return m, d, bodies, vadr, vnum


def self_contact_rows(m, d, elements: np.ndarray, flagged: np.ndarray) -> np.ndarray:
    """Constraint rows of this step's cloth-cloth contacts touching a flagged vertex (between
    mj_step1 and mj_step2)."""
    n = d.ncon
    if n == 0:
        return np.zeros(0, dtype=np.int64)
    c = d.contact
    own = (c.flex[:n, 0] == 0) & (c.flex[:n, 1] == 0) & (c.efc_address[:n] >= 0)
    idx = np.flatnonzero(own)
    if len(idx) == 0:
        return idx
    touches = np.zeros(len(idx), dtype=bool)
    for side in (0, 1):
        elem, vert = c.elem[idx, side], c.vert[idx, side]
        e = elem >= 0
        touches[e] |= flagged[elements[elem[e]]].any(axis=1)
        v = ~e & (vert >= 0)
        touches[v] |= flagged[vert[v]]
    idx = idx[touches]
    if len(idx) == 0:
        return idx
    dim = c.dim[idx]
    pyramidal = m.opt.cone == mujoco.mjtCone.mjCONE_PYRAMIDAL
    count = np.where(pyramidal & (dim > 1), 2 * (dim - 1), dim)
    start = c.efc_address[idx]
    return np.repeat(start - np.cumsum(count) + count, count) + np.arange(count.sum())


def run(args: argparse.Namespace) -> dict:
    m, d, bodies, vadr, vnum = build(args)
    eadr, enum = int(m.flex_elemdataadr[0]), int(m.flex_elemnum[0])
    elements = m.flex_elem[eadr : eadr + 3 * enum].reshape(enum, 3).astype(np.int64)
    mujoco.mj_forward(m, d)
    rest = d.flexvert_xpos[vadr : vadr + vnum].astype(np.float64)
    centred = rest - rest.mean(0)
    _, _, axes = np.linalg.svd(centred, full_matrices=False)
    uv = centred @ axes[:2].T
    tris = common.orient_ccw(elements, uv)
    masses = m.body_mass[bodies].astype(np.float64)  # what the simulator integrates with
    dt = float(m.opt.timestep)
    thickness = 2.0 * float(m.flex_radius[0])
    steps = common.steps_of(args)
    switch_step = int(round(args.switch_time / dt)) if args.selfcollide == "after" else steps + 1
    on, off = int(mujoco.mjtFlexSelf.mjFLEXSELF_AUTO), int(mujoco.mjtFlexSelf.mjFLEXSELF_NONE)
    m.flex_selfcollide[0] = off
    coupling = common.Coupling(
        args,
        tris,
        uv,
        masses,
        dt,
        thickness,
        sim=f"mujoco-self-{args.selfcollide}",
        extra={"scene": args.scene, "vertices": vnum, "mass": args.mass, "switch_step": switch_step},
        self_contact="daemon" if args.selfcollide == "off" else "simulator",
    )
    dropped = 0
    try:
        for step in range(steps):
            if step == switch_step:
                m.flex_selfcollide[0] = on
            pos = d.flexvert_xpos[vadr : vadr + vnum]
            r = coupling.step(step, pos)
            if coupling.nonfinite:
                break
            if r is not None:
                d.xfrc_applied[bodies, :3] = r.forces
                flagged = r.flags != 0
            else:
                d.xfrc_applied[bodies, :3] = 0.0
                flagged = None
            if flagged is None or not flagged.any() or step < switch_step:
                mujoco.mj_step(m, d)
            else:
                mujoco.mj_step1(m, d)
                rows = self_contact_rows(m, d, elements, flagged)
                if len(rows):
                    d.efc_D[rows] = 0.0
                    dropped += len(rows)
                mujoco.mj_step2(m, d)
        s = coupling.summary(dropped_contact_rows=dropped)
    finally:
        coupling.close()
    return s


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    common.add_common_args(p)
    p.add_argument("--selfcollide", choices=["after", "off"], default="after")
    p.add_argument("--switch-time", type=float, default=0.8, help="seconds (default 0.8)")
    p.add_argument("--radius", type=float, default=0.004, help="flex radius (m)")
    p.add_argument("--damping", type=float, default=0.002, help="flex edge damping")
    args = p.parse_args(argv)
    if args.scene not in SCENES:
        p.error(f"--scene must be one of {sorted(SCENES)}")
    return common.main_guard(lambda: run(args))


if __name__ == "__main__":
    sys.exit(main())
