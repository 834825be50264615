"""The Python wire types and QoS against the Rust protocol crate (`proto/src`)."""

from __future__ import annotations

import ctypes
import re
from pathlib import Path

import pytest

from untangle_client import wire

PROTO = Path(__file__).resolve().parents[3] / "proto" / "src"


def rust_qos() -> dict:
    """`pub mod NAME { pub const KEY: usize = VALUE; ... }` of qos.rs, as {NAME: {KEY: VALUE}}."""
    text = (PROTO / "qos.rs").read_text()
    out = {}
    for name, body in re.findall(r"pub mod (\w+) \{(.*?)\n\}", text, flags=re.S):
        consts = {}
        for key, value in re.findall(r"pub const (\w+): \w+ = ([^;]+);", body):
            v = value.strip()
            consts[key] = {"true": True, "false": False}.get(v, v)
        out[name] = consts
    return out


@pytest.mark.skipif(not (PROTO / "qos.rs").exists(), reason="needs the repository's proto/src")
def test_qos_matches_the_protocol_crate() -> None:
    q = rust_qos()
    for name, ours in [
        ("mesh", wire.QoS.MESH),
        ("state", wire.QoS.STATE),
        ("corrections", wire.QoS.CORRECTIONS),
        ("stats", wire.QoS.STATS),
    ]:
        r = q[name]
        theirs = tuple(
            int(r[k])
            for k in (
                "MAX_PUBLISHERS",
                "MAX_SUBSCRIBERS",
                "HISTORY_SIZE",
                "SUBSCRIBER_MAX_BUFFER_SIZE",
                "SUBSCRIBER_MAX_BORROWED_SAMPLES",
            )
        )
        assert ours == theirs, name
        assert r["ENABLE_SAFE_OVERFLOW"] is wire.QoS.SAFE_OVERFLOW
    assert int(q["event"]["MAX_NOTIFIERS"]) == wire.QoS.EVENT_MAX_NOTIFIERS
    assert int(q["event"]["MAX_LISTENERS"]) == wire.QoS.EVENT_MAX_LISTENERS


@pytest.mark.skipif(not (PROTO / "lib.rs").exists(), reason="needs the repository's proto/src")
def test_type_names_and_constants_match_the_protocol_crate() -> None:
    text = (PROTO / "lib.rs").read_text()
    names = set(re.findall(r'#\[type_name\("([^"]+)"\)\]', text))
    assert names == {
        t.type_name()
        for t in (wire.MeshHeader, wire.StateHeader, wire.VertexCorrection, wire.CorrectionsHeader, wire.Stats)
    }
    events = dict(re.findall(r"pub const (\w+): usize = (\d+);", text))
    assert int(events["MESH_SENT"]) == wire.MESH_SENT
    assert int(events["STATE_SENT"]) == wire.STATE_SENT
    assert int(events["CORRECTIONS_SENT"]) == wire.CORRECTIONS_SENT
    assert int(events["STATS_REQUEST"]) == wire.STATS_REQUEST
    assert int(events["STATS_SENT"]) == wire.STATS_SENT
    assert int(events["MAX"]) == wire.EVENT_ID_MAX
    statuses = re.findall(r"Status::\w+ => \"(\w+)\"", text)
    assert statuses == [wire.STATUS_NAMES[i] for i in range(len(statuses))]


def test_layouts() -> None:
    assert ctypes.sizeof(wire.MeshHeader) == 40
    assert ctypes.sizeof(wire.StateHeader) == 40
    assert ctypes.sizeof(wire.VertexCorrection) == 28 == wire.CORRECTION_DTYPE.itemsize
    assert ctypes.sizeof(wire.CorrectionsHeader) == 352
    assert ctypes.sizeof(wire.Stats) == 96
    assert wire.MAGIC.to_bytes(4, "little") == b"UNTG"
    assert wire.status_name(99) == "99"
