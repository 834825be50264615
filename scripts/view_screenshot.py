"""A screenshot of a Rerun recording of untangle's view, at its most tangled frame.

    python3 scripts/view_screenshot.py demo.rrd docs/view-demo.png [--frame N] [--size 900x540]

Needs rerun-sdk 0.36.3 (the view's version) and, without a display, Xvfb and a software Vulkan
driver (Debian: xvfb xauth mesa-vulkan-drivers libvulkan1 libxkbcommon-x11-0). The recording is
served as a dataset by the SDK's local server so the viewer opens it at one frame, with a layout
of its own: the cloth's 3D view beside the plots of pairs and paths. The viewer writes the PNG
(at twice the window's size) and quits.
"""

import argparse
import os
import shutil
import subprocess
import sys
import tempfile

import numpy as np
import rerun as rr
import rerun.blueprint as rrb


def most_tangled(store, rrd: str, timeline: str):
    table = store.reader(index=timeline).to_arrow_table()
    cols = [c for c in table.column_names if c.endswith("/intersecting_pairs:Scalars:scalars")]
    if not cols:
        sys.exit(f"{rrd}: no intersecting_pairs plot: not a recording of untangle's view")
    stream = cols[0].split("/")[2]
    best, frame = -1.0, 0
    for f, v in zip(table[timeline].to_pylist(), table[cols[0]].to_pylist()):
        if v is not None and v[0] > best:
            best, frame = v[0], f
    return stream, frame


def camera(store, stream: str, timeline: str, frame: int):
    """An orbital eye looking at the cloth's box at `frame` from above one corner."""
    cloth = f"/world/{stream}/cloth"
    t = store.reader(index=timeline, contents=cloth, fill_latest_at=True,
                     using_index_values=[frame]).to_arrow_table()
    p = np.array(t[f"{cloth}:Mesh3D:vertex_positions"][0].as_py(), dtype=float)
    lo, hi = p.min(axis=0), p.max(axis=0)
    center, extent = (lo + hi) / 2, float(np.linalg.norm(hi - lo))
    up = [0.0, 0.0, 1.0]
    coords = [c for c in store.schema().column_names() if c.startswith("/world:ViewCoordinates")]
    if coords:
        v = store.reader(index=None, contents="/world").to_arrow_table()[coords[0]][0].as_py()
        if v and v[0] == [3, 1, 6]:  # Right, Up, Back (Up 1, Right 3, Back 6)
            up = [0.0, 1.0, 0.0]
    offset = np.array([0.35, -0.5, 0.45]) if up[2] else np.array([0.35, 0.45, 0.5])
    return rrb.EyeControls3D(kind=rrb.Eye3DKind.Orbital, position=(center + offset * extent).tolist(),
                             look_target=center.tolist(), eye_up=up)


def blueprint(stream: str, timeline: str, eye) -> rrb.Blueprint:
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Spatial3DView(name="cloth", origin=f"/world/{stream}", eye_controls=eye),
            rrb.Vertical(
                rrb.TimeSeriesView(
                    name="intersecting pairs", origin=f"/plots/{stream}/intersecting_pairs"
                ),
                rrb.TimeSeriesView(name="paths by kind", origin=f"/plots/{stream}/paths"),
            ),
            column_shares=[3, 2],
        ),
        rrb.TimePanel(timeline=timeline, play_state="paused", state="collapsed"),
        collapse_panels=True,
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("rrd")
    ap.add_argument("png")
    ap.add_argument("--frame", type=int, help="the frame to show (default: the most tangled)")
    ap.add_argument("--timeline", default="frame", help="frame, or iteration for a resolve")
    ap.add_argument("--size", default="900x540", help="the viewer's window (the PNG is twice)")
    args = ap.parse_args()
    rrd = os.path.abspath(args.rrd)
    store = rr.experimental.RrdReader(rrd).stream().collect()
    stream, frame = most_tangled(store, rrd, args.timeline)
    if args.frame is not None:
        frame = args.frame
    eye = camera(store, stream, args.timeline, frame)
    viewer = shutil.which("rerun") or os.path.join(os.path.dirname(sys.executable), "rerun")
    with tempfile.TemporaryDirectory() as tmp:
        rbl = os.path.join(tmp, "view.rbl")
        # A dataset's blueprint is keyed by the dataset's id, which the server names.
        blueprint(stream, args.timeline, eye).save("view", rbl)
        with rr.server.Server(host="127.0.0.1", datasets={"view": [rrd]}) as server:
            ds = server.client().get_dataset("view")
            ds.register_blueprint("file://" + rbl)
            url = ds.segment_url(ds.segment_ids()[0], args.timeline, frame)
            out = os.path.abspath(args.png)
            if os.path.exists(out):
                os.remove(out)
            cmd = [viewer, "--new", "--window-size", args.size, "--screenshot-to", out, "--threads", "1", url]
            if not os.environ.get("DISPLAY"):
                # A screen larger than the window keeps Xvfb's pointer (at its centre) off the
                # window, so no hover box covers the view.
                w, h = (int(x) for x in args.size.split("x"))
                cmd = ["xvfb-run", "-a", "-s", f"-screen 0 {2 * w + 64}x{2 * h + 64}x24"] + cmd
            # The viewer shows its own info and warning log lines (software rasterizer, ...) as
            # toasts over the picture: errors only. It may exit nonzero after saving the
            # picture: the picture is what counts.
            env = {**os.environ, "RUST_LOG": "error"}
            subprocess.run(cmd, capture_output=True, timeout=300, env=env)
            if not os.path.exists(out):
                sys.exit(f"the viewer wrote no picture ({' '.join(cmd)})")
    print(f"{out}: {stream} at {args.timeline} {frame}")


if __name__ == "__main__":
    main()
