"""The Rerun view, read back with the matching viewer SDK (rerun-sdk 0.36.3, its dataframe
reader): a demo's recording, a replay turned into a recording without a daemon, and a resolve.

``$UNTANGLE_BIN`` is an untangle built with the ``rerun`` feature (scripts/test.sh builds it).
"""

import json
import os
import signal
import subprocess
from pathlib import Path

import pytest
import rerun as rr

ROOT = Path(__file__).resolve().parents[2]
BIN = os.environ.get("UNTANGLE_BIN", str(ROOT / "target" / "release" / "untangle"))
KINDS = ["CLOSED", "LL", "BLI", "BLB", "BB", "BI", "II"]


def run(*args, **kw):
    return subprocess.run([BIN, *map(str, args)], check=True, capture_output=True, text=True,
                          timeout=600, **kw)


def table(path, timeline):
    store = rr.experimental.RrdReader(str(path)).stream().collect()
    return store, store.reader(index=timeline).to_arrow_table()


def column(tbl, entity, component):
    name = f"{entity}:{component}"
    assert name in tbl.column_names, f"no {name} among {sorted(tbl.column_names)}"
    return tbl[name]


def per_row(tbl, entity, component, index):
    """{index value: the list logged at it} for the rows where the entity logged the component."""
    col = column(tbl, entity, component)
    out = {}
    for i, v in zip(tbl[index].to_pylist(), col.to_pylist()):
        if v is not None:
            out[i] = v
    return out


def scalars(tbl, entity, index):
    return {i: v[0] for i, v in per_row(tbl, entity, "Scalars:scalars", index).items()}


def stream_of(store, prefix):
    names = sorted({p.split("/")[2] for p in store.schema().entity_paths()
                    if p.startswith(f"/{prefix}/")})
    assert len(names) == 1, names
    return names[0]


@pytest.fixture(scope="module")
def demo(tmp_path_factory):
    d = tmp_path_factory.mktemp("demo")
    rrd, rec = d / "demo.rrd", d / "demo.bin"
    out = run("demo", "--frames", 300, "--rate", 0, "--json", "--no-picture",
              "--session", f"rr-view-{os.getpid()}", "--record", rec, "--rerun", rrd)
    lines = [json.loads(l) for l in out.stdout.splitlines() if l.startswith("{")]
    pairs = {l["frame"]: l["intersecting_pairs"] for l in lines if "frame" in l}
    flagged = {l["frame"]: l["flagged_vertices"] for l in lines if "frame" in l}
    return rrd, rec, pairs, flagged


def test_a_demo_recording_has_the_cloth_paths_regions_and_arrows_of_every_tangled_frame(demo):
    rrd, _, sent, _ = demo
    store, tbl = table(rrd, "frame")
    client = stream_of(store, "world")
    w, p = f"/world/{client}", f"/plots/{client}"
    pairs = scalars(tbl, f"{p}/intersecting_pairs", "frame")
    # Every frame the mock got an answer for is on the timeline, with the daemon's count.
    assert pairs == sent
    tangled = [f for f, n in pairs.items() if n > 0]
    clean = [f for f, n in pairs.items() if n == 0]
    assert len(tangled) > 20 and clean, (len(tangled), len(clean))

    # The mesh: triangles once (576 vertices, the 24 x 24 drape), positions every frame.
    tris = per_row(tbl, f"{w}/cloth", "Mesh3D:triangle_indices", "frame")
    assert len(tris) == 1 and len(next(iter(tris.values()))) == 2 * 23 * 23
    positions = per_row(tbl, f"{w}/cloth", "Mesh3D:vertex_positions", "frame")
    assert sorted(positions) == sorted(pairs)
    assert all(len(v) == 24 * 24 for v in positions.values())

    # The view kept up with the daemon (it drops a frame's heavy parts only when it is tens of
    # megabytes behind, and plots each drop).
    assert set(scalars(tbl, f"{p}/view_dropped_frames", "frame").values()) == {0}
    strips = per_row(tbl, f"{w}/paths", "LineStrips3D:strips", "frame")
    arrows = per_row(tbl, f"{w}/forces", "Arrows3D:vectors", "frame")
    inside = per_row(tbl, f"{w}/inside", "Points3D:positions", "frame")
    kinds = {k: scalars(tbl, f"{p}/paths/{k}", "frame") for k in KINDS}
    for f in tangled:
        n_paths = sum(kinds[k][f] for k in KINDS)
        assert n_paths > 0, f
        assert len(strips[f]) == n_paths, f
        assert all(len(s) >= 2 for s in strips[f]), f
        assert len(arrows[f]) > 0, f
    # Some tangled frame has an inside region.
    assert any(len(inside[f]) > 0 for f in tangled)
    # A clean frame's paths are cleared (an empty batch), not left from the frame before.
    assert all(len(strips[f]) == 0 for f in clean)
    labels = per_row(tbl, f"{w}/paths", "LineStrips3D:labels", "frame")
    assert any(l.split()[0] in KINDS and "partner" in l for f in tangled for l in labels[f])


def test_a_replay_into_the_view_needs_no_daemon_and_gives_the_daemons_answers(demo, tmp_path):
    _, rec, sent, flagged = demo
    rrd = tmp_path / "replay.rrd"
    out = run("replay", rec, "--rerun", rrd, "--rerun-every", 10, "--rerun-paths-only", "--json")
    lines = [json.loads(l) for l in out.stdout.splitlines()]
    assert {l["frame"]: l["intersecting_pairs"] for l in lines} == sent
    # The response too (flags depend on the masses, time step and closed loop as declared).
    assert {l["frame"]: l["flagged_vertices"] for l in lines} == flagged
    store, tbl = table(rrd, "frame")
    assert stream_of(store, "plots") == "replay"
    pairs = scalars(tbl, "/plots/replay/intersecting_pairs", "frame")
    assert pairs == sent
    # The throttle: the heavy parts only every 10th frame, and only with paths (or the first
    # clean one after them), besides the mesh's first frame, which brings the triangles.
    logged = sorted(per_row(tbl, "/world/replay/paths", "LineStrips3D:strips", "frame"))
    frames = sorted(sent)
    assert logged[0] == frames[0]
    tris = per_row(tbl, "/world/replay/cloth", "Mesh3D:triangle_indices", "frame")
    assert sorted(tris) == [frames[0]]
    assert all(frames.index(f) % 10 == 0 for f in logged[1:])
    for before, f in zip(logged, logged[1:]):
        assert sent[f] > 0 or sent[before] > 0, (before, f)
    assert any(sent[f] > 0 for f in logged)
    # Some clean 10th frame after the first is left out.
    assert any(sent[f] == 0 and f not in logged for f in frames[10::10])


def test_resolve_logs_one_step_per_iteration(tmp_path):
    fixture = ROOT / "tests" / "fixtures" / "garments" / "polo_front_through_back.obj"
    rrd = tmp_path / "resolve.rrd"
    out = run("resolve", fixture, "-o", tmp_path / "out.obj", "--json", "--rerun", rrd)
    reports = [json.loads(l) for l in out.stdout.splitlines()]
    iterations = [r for r in reports if "iteration" in r]
    summary = reports[-1]["summary"]
    assert summary["clean"]
    store, tbl = table(rrd, "iteration")
    pairs = scalars(tbl, "/plots/resolve/intersecting_pairs", "iteration")
    # Each reported iteration, and the mesh written one step after the last.
    assert len(pairs) == len(iterations) + 1
    assert iterations[0]["intersecting_pairs"] > 0
    assert [pairs[r["iteration"]] for r in iterations] == [r["intersecting_pairs"] for r in iterations]
    assert pairs[max(pairs)] == 0
    strips = per_row(tbl, "/world/resolve/paths", "LineStrips3D:strips", "iteration")
    assert len(strips[0]) > 0 and len(strips[max(pairs)]) == 0


def test_a_recording_that_cannot_be_written_is_refused_before_any_work(tmp_path):
    bad = tmp_path / "missing" / "x.rrd"
    fixture = ROOT / "tests" / "fixtures" / "garments" / "polo_front_through_back.obj"
    out = tmp_path / "out.obj"
    for args in (["resolve", fixture, "-o", out, "--rerun", bad],
                 ["demo", "--frames", 5, "--no-picture", "--rerun", bad]):
        r = subprocess.run([BIN, *map(str, args)], capture_output=True, text=True, timeout=120)
        assert r.returncode == 2, (args, r.stderr)
        assert f"cannot write the Rerun recording {bad}" in r.stderr, r.stderr
    assert not out.exists()


def test_a_daemon_serving_two_simulators_logs_each_as_its_own_stream(tmp_path):
    rrd = tmp_path / "two.rrd"
    session = f"rr-two-{os.getpid()}"
    daemon = subprocess.Popen([BIN, "serve", "--session", session, "--rerun", str(rrd)],
                              stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    try:
        mocks = [subprocess.Popen([BIN, "mock", "--session", session, "--size", str(n),
                                   "--frames", "120", "--rate", "0", "--json"],
                                  stdout=subprocess.PIPE, text=True) for n in (12, 16)]
        sent = []
        for m in mocks:
            out, _ = m.communicate(timeout=300)
            assert m.returncode == 0
            lines = [json.loads(l) for l in out.splitlines() if '"frame"' in l]
            sent.append({l["frame"]: l["intersecting_pairs"] for l in lines})
    finally:
        daemon.send_signal(signal.SIGTERM)
        daemon.wait(timeout=30)
    assert daemon.returncode == 0, daemon.stderr.read()
    store, tbl = table(rrd, "frame")
    streams = sorted({p.split("/")[2] for p in store.schema().entity_paths()
                      if p.startswith("/world/")})
    assert len(streams) == 2 and all(s.startswith("client_") for s in streams), streams
    got = []
    for s in streams:
        pairs = scalars(tbl, f"/plots/{s}/intersecting_pairs", "frame")
        cloth = per_row(tbl, f"/world/{s}/cloth", "Mesh3D:vertex_positions", "frame")
        assert sorted(cloth) == sorted(pairs)
        got.append((len(next(iter(cloth.values()))), pairs))
    # Each client's frames under its own stream, with its own mesh.
    assert sorted(got, key=lambda g: g[0]) == [(144, sent[0]), (256, sent[1])]
