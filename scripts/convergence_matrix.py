#!/usr/bin/env python3
"""The convergence matrix: does `untangle serve`, with its default settings, untangle
every simulator's cloth whatever the vertex masses and the time step?

Simulators (``--sims``):
  mock-col      `untangle mock` (its self-collision on after the drop; honours the flags)
  mock-nocol    `untangle mock --no-collision` (no self-collision: only its weak repulsion)
  mujoco-after  scripts/sims/mujoco_cloth.py --selfcollide after (flex self-collision on at 0.8 s)
  mujoco-off    scripts/sims/mujoco_cloth.py --selfcollide off
  newton-after  scripts/sims/newton_cloth.py --self-contact after (VBD self-contact on at 0.8 s)
  newton-off    scripts/sims/newton_cloth.py --self-contact off
x vertex masses (``--masses``, kg; default 0.0001 0.001 0.01) x time steps (``--dts``, s;
default 0.0005 0.002 1/120 0.008) x two scenes per simulator (``--scenes``: ``a``, ``b``):
  mock    a = drape, 24 x 24 vertices       b = offset, 16 x 16
  mujoco  a = ballbox, 34 x 34              b = ball, 20 x 20
  newton  a = ballbox, 16 x 16              b = ball, 12 x 12
Every cell runs twice, each run with its own fresh `untangle serve --session ...` (default
settings, no --config): coupled (corrections applied as sent, flags honoured) and its baseline
(the same run, corrections and flags ignored; the daemon still counts the pairs).

The simulated time per cell is fixed (``--time``: 3 s for the mock, 2 s for MuJoCo and Newton,
whose self-collision switches on at 0.8 s), so a cell has round(T / dt) frames. A cell *holds*
when the coupled run reaches 0 intersecting pairs and stays at 0 over the last 20% of its frames
(every one of them analysed, status ok, no NaN); it is *worse* when its final pairs exceed its
baseline's. ``to 0`` is the frames (and simulated seconds) from the first tangled frame to the
frame from which the cloth stays at 0. Cells whose baseline never tangled (peak 0) are marked
``(no tangle)``: they hold trivially.

Runtime on this 2-core machine with 2 jobs: the full matrix (144 cells, 288 runs) takes about
30-40 minutes; MuJoCo's 34 x 34 cloth at 0.5 ms (4000 steps, about 25 ms a step with its
self-collision on) and Newton at 0.5 ms dominate. ``--quick``: 1 g, 2 ms and 1/120 s, scene a
only (12 cells, a few minutes).

Output: a markdown table per simulator x scene x mass x dt, and a summary line; every run's
result is appended to ``--out``/runs.jsonl as it finishes (``--resume`` reuses those), the table
is also written to ``--out``/table.md.

    python scripts/convergence_matrix.py --quick
    python scripts/convergence_matrix.py --sims mujoco-after,newton-after --masses 0.001 --dts 0.002
    python scripts/convergence_matrix.py --out /tmp/cm --resume          # the full matrix

Needs: the Python client (pip install -e clients/python), scripts/requirements-bench.txt
(mujoco, newton, warp-lang), and a release build of the daemon (--untangle).
"""

from __future__ import annotations

import argparse
import concurrent.futures as cf
import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path
from typing import Any, Dict, List, Optional, Tuple

REPO = Path(__file__).resolve().parents[1]
SIMS_DIR = REPO / "scripts" / "sims"

SIMS = ["mock-col", "mock-nocol", "mujoco-after", "mujoco-off", "newton-after", "newton-off"]
MASSES = [0.0001, 0.001, 0.01]
DTS = [0.0005, 0.002, 1.0 / 120.0, 0.008]
SCENES = {
    "mock": {"a": ("drape", 24), "b": ("offset", 16)},
    "mujoco": {"a": ("ballbox", 34), "b": ("ball", 20)},
    "newton": {"a": ("ballbox", 16), "b": ("ball", 12)},
}
SIM_TIME = {"mock": 3.0, "mujoco": 2.0, "newton": 2.0}
# --repeat: the relative mass perturbation of each repeat of a coupled run (the first is none).
PERTURB = [0.0, 1e-3, -1e-3, 3e-3, -3e-3, 1e-2, -1e-2, 3e-2, -3e-2, 1e-1]
# Rough cost of one step in ms (sim + daemon), to start the longest runs first.
STEP_COST = {
    ("mock", "a"): 1.0,
    ("mock", "b"): 0.5,
    ("mujoco", "a"): 22.0,
    ("mujoco", "b"): 6.0,
    ("newton", "a"): 8.0,
    ("newton", "b"): 6.0,
}


def family(sim: str) -> str:
    return sim.split("-")[0]


def fmt_dt(dt: float) -> str:
    if abs(dt - 1.0 / 120.0) < 1e-9:
        return "1/120 s"
    return f"{dt * 1e3:g} ms"


def fmt_mass(m: float) -> str:
    return f"{m * 1e3:g} g"


class Run:
    """One run: a simulator process coupled (or not) to its own fresh daemon."""

    def __init__(
        self, sim: str, scene: str, mass: float, dt: float, untangle: bool, t: float, repeat: int = 0
    ):
        self.sim, self.scene, self.mass, self.dt, self.untangle = sim, scene, mass, dt, untangle
        self.time = t
        self.frames = max(1, int(round(t / dt)))
        # Repeat i > 0 runs with every vertex mass scaled by 1 + PERTURB[i].
        self.repeat = repeat

    @property
    def key(self) -> str:
        k = f"{self.sim}|{self.scene}|{self.mass:g}|{self.dt:.9g}|{'on' if self.untangle else 'base'}|{self.time:g}"
        return k + (f"|r{self.repeat}" if self.repeat else "")

    @property
    def run_mass(self) -> float:
        return self.mass * (1.0 + PERTURB[self.repeat])

    def cost(self) -> float:
        c = STEP_COST[(family(self.sim), self.scene)] * self.frames
        return c * (1.0 if self.untangle else 0.8)

    def command(self, untangle_bin: str, session: str) -> List[str]:
        fam = family(self.sim)
        name, size = SCENES[fam][self.scene]
        if fam == "mock":
            cmd = [
                untangle_bin, "mock", "--session", session, "--scene", name, "--size", str(size),
                "--frames", str(self.frames), "--json", "--vertex-mass", repr(self.run_mass),
                "--dt", repr(self.dt), "--timeout", "20",
            ]
            if self.sim == "mock-nocol":
                cmd.append("--no-collision")
            if not self.untangle:
                cmd.append("--no-untangle")
            return cmd
        script = SIMS_DIR / ("mujoco_cloth.py" if fam == "mujoco" else "newton_cloth.py")
        mode = self.sim.split("-", 1)[1]
        cmd = [
            sys.executable, str(script), "--session", session, "--scene", name, "--size",
            str(size), "--mass", repr(self.run_mass), "--dt", repr(self.dt), "--steps",
            str(self.frames), "--json", "--timeout", "20",
        ]
        cmd += ["--selfcollide", mode] if fam == "mujoco" else ["--self-contact", mode]
        if not self.untangle:
            cmd.append("--no-untangle")
        return cmd


_session_counter = [0]
_session_lock = threading.Lock()


def new_session() -> str:
    with _session_lock:
        _session_counter[0] += 1
        return f"cm{os.getpid()}-{_session_counter[0]}"


def wait_for_daemon(proc: subprocess.Popen, session: str, timeout: float = 20.0) -> None:
    """Waits until the daemon has created its services (a client can open them)."""
    import untangle_client as uc

    deadline = time.monotonic() + timeout
    while True:
        if proc.poll() is not None:
            err = proc.stderr.read().decode(errors="replace") if proc.stderr else ""
            raise RuntimeError(f"`untangle serve` exited with {proc.returncode}: {err[-500:]}")
        try:
            uc.Client(session=session, timeout=0.2).close()
            return
        except TimeoutError:
            if time.monotonic() > deadline:
                raise RuntimeError("`untangle serve` did not open its services in time")


def stop(proc: subprocess.Popen) -> None:
    if proc.poll() is None:
        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(timeout=5)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


def parse_stream(text: str) -> Tuple[List[Tuple[int, int]], Dict[str, Any], List[str]]:
    """(frame, pairs) per analysed frame (-1 = not ok / NaN), the summary object, bad statuses."""
    frames: List[Tuple[int, int]] = []
    summary: Dict[str, Any] = {}
    bad: List[str] = []
    for line in text.splitlines():
        line = line.strip()
        if not line.startswith("{"):
            continue
        try:
            o = json.loads(line)
        except json.JSONDecodeError:
            continue
        if "frame" in o and "intersecting_pairs" in o:
            status = o.get("status", "ok")
            pairs = int(o["intersecting_pairs"])
            if status != "ok":
                bad.append(str(status))
                pairs = -1
            frames.append((int(o["frame"]), pairs))
        elif o.get("summary") or "final_intersecting_pairs" in o:
            summary = o
    return frames, summary, bad


def execute(
    run: Run, untangle_bin: str, wall_limit: float, config: Optional[str] = None
) -> Dict[str, Any]:
    """Starts a daemon, runs the simulator against it, returns the run's result."""
    session = new_session()
    t0 = time.monotonic()
    daemon = subprocess.Popen(
        [untangle_bin, "serve", "--session", session] + (["--config", config] if config else []),
        stdin=subprocess.DEVNULL,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        env={**os.environ, "RUST_LOG": "warn"},
    )
    out, err, rc = "", "", None
    try:
        wait_for_daemon(daemon, session)
        cmd = run.command(untangle_bin, session)
        env = {**os.environ, "OMP_NUM_THREADS": "1", "PYTHONUNBUFFERED": "1"}
        try:
            p = subprocess.run(
                cmd, capture_output=True, text=True, timeout=wall_limit, env=env, cwd=str(REPO)
            )
            out, err, rc = p.stdout, p.stderr, p.returncode
        except subprocess.TimeoutExpired as e:
            out = e.stdout.decode(errors="replace") if isinstance(e.stdout, bytes) else (e.stdout or "")
            err, rc = f"timed out after {wall_limit} s", "timeout"
    except RuntimeError as e:
        err, rc = str(e), "daemon"
    finally:
        stop(daemon)
    frames, summary, bad = parse_stream(out)
    pairs = [p for _, p in frames]
    res: Dict[str, Any] = {
        "key": run.key,
        "sim": run.sim,
        "scene": run.scene,
        "mass": run.mass,
        "dt": run.dt,
        "untangle": run.untangle,
        "repeat": run.repeat,
        "frames": run.frames,
        "time": run.time,
        "rc": rc,
        "wall_s": round(time.monotonic() - t0, 1),
        "analysed": len(frames),
        "final_pairs": pairs[-1] if pairs else None,
        "peak_pairs": max(pairs) if pairs else None,
        "bad": len(bad) + (1 if summary.get("non_finite") else 0),
        "bad_statuses": sorted(set(bad))[:5],
        "max_step": summary.get("max_step"),
        # 40 evenly spaced (frame, pairs) samples, to see how a run went.
        "trace": frames[:: max(1, len(frames) // 40)],
    }
    if rc not in (0,):
        res["error"] = (err or "")[-600:]
    if run.untangle and frames:
        tail_start = run.frames - max(1, run.frames // 5)
        tail = [p for f, p in frames if f >= tail_start]
        complete_tail = len(tail) >= run.frames - tail_start
        res["hold"] = bool(
            rc == 0 and complete_tail and tail and all(p == 0 for p in tail)
            and not summary.get("non_finite")
        )
        first_tangled = next((f for f, p in frames if p > 0), None)
        last_nonzero = max((f for f, p in frames if p != 0), default=None)
        res["first_tangled"] = first_tangled
        res["last_nonzero"] = last_nonzero
        res["tail_max"] = max(tail) if tail else None
        res["frames_to_0"] = (
            (last_nonzero + 1 - first_tangled)
            if first_tangled is not None and last_nonzero is not None and res["hold"]
            else None
        )
    return res


def cells_of(args) -> List[Tuple[str, str, float, float]]:
    return [
        (sim, sc, m, dt)
        for sim in args.sims
        for sc in args.scenes
        for m in args.masses
        for dt in args.dts
    ]


def render(
    cells, results: Dict[str, Dict[str, Any]], times: Dict[str, float], repeats: int = 1
) -> Tuple[str, str]:
    lines = [
        "| simulator | scene | mass | dt | frames | hold | final pairs | baseline final | baseline peak | to 0 (frames / s) | worse |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    held = total = worse = done = tangled = held_tangled = failed = 0
    rep_runs = rep_held = rep_always = 0
    for sim, sc, m, dt in cells:
        t = times[family(sim)]
        on = results.get(Run(sim, sc, m, dt, True, t).key)
        base = results.get(Run(sim, sc, m, dt, False, t).key)
        name, size = SCENES[family(sim)][sc]
        frames = max(1, int(round(t / dt)))
        total += 1
        if on is None or base is None:
            lines.append(
                f"| {sim} | {name} {size}x{size} | {fmt_mass(m)} | {fmt_dt(dt)} | {frames} | not run | | | | | |"
            )
            continue
        done += 1
        h = bool(on.get("hold"))
        hold_text = "yes" if h else "no"
        if repeats > 1:
            reps = [on] + [results.get(Run(sim, sc, m, dt, True, t, i).key) for i in range(1, repeats)]
            k = sum(bool(r and r.get("hold")) for r in reps)
            hold_text = f"{k}/{repeats}"
        fp, bp = on.get("final_pairs"), base.get("final_pairs")
        is_worse = fp is None or (bp is not None and fp > bp) or fp < 0
        no_tangle = (base.get("peak_pairs") or 0) == 0 and (on.get("peak_pairs") or 0) == 0
        held += h
        worse += is_worse
        if not no_tangle:
            tangled += 1
            held_tangled += h
            if repeats > 1:
                rep_runs += repeats
                rep_held += k
                rep_always += k == repeats
        f0 = on.get("frames_to_0")
        to0 = f"{f0} / {f0 * dt:.2f}" if f0 is not None else "-"
        note = ""
        if on.get("bad"):
            note += f" ({on['bad']} bad: {','.join(on.get('bad_statuses') or []) or 'NaN'})"
        on_failed = on.get("rc") not in (0,)
        if on_failed:
            note += f" (rc {on.get('rc')})"
        failed += on_failed or base.get("rc") not in (0,)
        if no_tangle:
            note += " (no tangle)"
        lines.append(
            f"| {sim} | {name} {size}x{size} | {fmt_mass(m)} | {fmt_dt(dt)} | {frames} | "
            f"{hold_text}{note} | {fp} | {bp} | {base.get('peak_pairs')} | {to0} | "
            f"{'WORSE' if is_worse else ''} |"
        )
    summary = (
        f"cells held {held} / {done} run ({total} selected); tangled cells held "
        f"{held_tangled} / {tangled}; cells worse than baseline {worse}"
    )
    if failed:
        summary += f"; cells with a run that did not finish {failed} (see the run lines)"
    if repeats > 1:
        summary += (
            f"; over {repeats} mass-perturbed repeats of each tangled cell: runs held "
            f"{rep_held} / {rep_runs}, cells held in every repeat {rep_always} / {tangled}"
        )
    return "\n".join(lines), summary


def main(argv: Optional[List[str]] = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--untangle", default=str(REPO / "target" / "release" / "untangle"))
    p.add_argument("--sims", default=",".join(SIMS), help="comma-separated, from: " + ",".join(SIMS))
    p.add_argument("--masses", default=",".join(map(str, MASSES)), help="kg, comma-separated")
    p.add_argument("--dts", default="0.0005,0.002,1/120,0.008", help="s, comma-separated (a/b ok)")
    p.add_argument("--scenes", default="a,b", help="a, b or a,b (see the module docstring)")
    p.add_argument("--time", type=float, default=0.0, help="simulated seconds per cell (0: per simulator)")
    p.add_argument("--frames", type=int, default=0, help="frames per cell (overrides --time)")
    p.add_argument("--quick", action="store_true", help="1 g; 2 ms and 1/120 s; scene a")
    p.add_argument("--jobs", type=int, default=2, help="runs in parallel (default 2)")
    p.add_argument(
        "--config",
        default="",
        help="a settings file (TOML) for every daemon, instead of the defaults (keep --out apart)",
    )
    p.add_argument(
        "--repeat",
        type=int,
        default=1,
        help=f"coupled runs per cell, repeat i with the masses scaled by 1 + {PERTURB[1:]}[i-1] "
        f"(at most {len(PERTURB)})",
    )
    p.add_argument("--wall-limit", type=float, default=1200.0, help="seconds per run")
    p.add_argument("--out", default="", help="directory for runs.jsonl and table.md")
    p.add_argument("--resume", action="store_true", help="reuse runs already in --out/runs.jsonl")
    p.add_argument(
        "--table-only",
        action="store_true",
        help="with --resume: print the table of the runs in --out/runs.jsonl, run nothing",
    )
    args = p.parse_args(argv)
    if args.table_only and not args.resume:
        p.error("--table-only reads --out/runs.jsonl: give --resume and --out")

    def num(s: str) -> float:
        if "/" in s:
            a, b = s.split("/")
            return float(a) / float(b)
        return float(s)

    args.sims = [s.strip() for s in args.sims.split(",") if s.strip()]
    for s in args.sims:
        if s not in SIMS:
            p.error(f"unknown simulator {s!r}: choose from {', '.join(SIMS)}")
    args.masses = [num(s) for s in args.masses.split(",") if s.strip()]
    args.dts = [num(s) for s in args.dts.split(",") if s.strip()]
    args.scenes = [s.strip() for s in args.scenes.split(",") if s.strip()]
    if args.quick:
        args.masses, args.dts, args.scenes = [0.001], [0.002, 1.0 / 120.0], ["a"]
    if not 1 <= args.repeat <= len(PERTURB):
        p.error(f"--repeat must be 1..{len(PERTURB)}")
    if not os.access(args.untangle, os.X_OK):
        p.error(f"no daemon binary at {args.untangle} (build it: cargo build --release)")

    times = dict(SIM_TIME)
    if args.time > 0:
        times = {k: args.time for k in times}
    out = Path(args.out or f"/tmp/convergence_matrix-{time.strftime('%Y%m%d-%H%M%S')}")
    out.mkdir(parents=True, exist_ok=True)
    log = out / "runs.jsonl"
    results: Dict[str, Dict[str, Any]] = {}
    if args.resume and log.exists():
        for line in log.read_text().splitlines():
            try:
                r = json.loads(line)
                results[r["key"]] = r
            except (json.JSONDecodeError, KeyError):
                pass

    cells = cells_of(args)
    runs: List[Run] = []
    for sim, sc, m, dt in cells:
        t = times[family(sim)]
        if args.frames > 0:
            t = args.frames * dt
            times[family(sim)] = t  # one --frames for all: keep the key consistent
        for untangle in (True, False):
            r = Run(sim, sc, m, dt, untangle, t)
            if args.frames > 0:
                r.frames = args.frames
            if r.key not in results and not args.table_only:
                runs.append(r)
        for i in range(1, args.repeat):
            r = Run(sim, sc, m, dt, True, t, i)
            if args.frames > 0:
                r.frames = args.frames
            if r.key not in results and not args.table_only:
                runs.append(r)
    runs.sort(key=lambda r: -r.cost())
    est = sum(r.cost() for r in runs) / 1e3 / max(1, args.jobs)
    print(
        f"{len(cells)} cells, {len(runs)} runs to do ({len(results)} reused), {args.jobs} jobs, "
        f"rough estimate {est / 60:.0f} min; results in {out}",
        flush=True,
    )
    lock = threading.Lock()
    t0 = time.monotonic()
    with cf.ThreadPoolExecutor(max_workers=max(1, args.jobs)) as pool:
        futs = {pool.submit(execute, r, args.untangle, args.wall_limit, args.config or None): r for r in runs}
        for i, fut in enumerate(cf.as_completed(futs), 1):
            r = futs[fut]
            try:
                res = fut.result()
            except Exception as e:  # noqa: BLE001 - one broken run must not stop the matrix
                res = {"key": r.key, "sim": r.sim, "rc": "exception", "error": repr(e)}
            with lock:
                results[r.key] = res
                with log.open("a") as f:
                    f.write(json.dumps(res) + "\n")
            tag = "on" if r.untangle else "base"
            extra = f" hold {res.get('hold')}" if r.untangle else ""
            print(
                f"[{i}/{len(runs)} {time.monotonic() - t0:6.0f}s] {r.sim} {r.scene} "
                f"{fmt_mass(r.mass)} {fmt_dt(r.dt)} {tag}: final {res.get('final_pairs')} "
                f"peak {res.get('peak_pairs')}{extra} rc {res.get('rc')} ({res.get('wall_s')} s)",
                flush=True,
            )
            if res.get("error") and res.get("rc") != 0:
                print("    " + res["error"].strip().splitlines()[-1][:300], flush=True)
    table, summary = render(cells, results, times, args.repeat)
    print()
    print(table)
    print()
    print(summary)
    (out / "table.md").write_text(table + "\n\n" + summary + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
