"""The Python wire types and QoS against the specification (`proto/PROTOCOL.md`) and the Rust
protocol crate (`proto/src`)."""

from __future__ import annotations

import ast
import ctypes
import re
from pathlib import Path
from typing import Dict, List, Tuple

import numpy as np
import pytest

from untangle_client import wire

PROTO = Path(__file__).resolve().parents[3] / "proto" / "src"
SPEC = PROTO.parent / "PROTOCOL.md"
needs_spec = pytest.mark.skipif(not SPEC.exists(), reason="needs the repository's proto/PROTOCOL.md")

_TYPE_SIZES = {"u8": 1, "u32": 4, "u64": 8, "f32": 4}
_CTYPES = {"u8": ctypes.c_uint8, "u32": ctypes.c_uint32, "u64": ctypes.c_uint64, "f32": ctypes.c_float}


def spec_types() -> Dict[str, Tuple[int, int, List[Tuple[int, str, str]]]]:
    """Each ``### `Name` (S bytes, alignment A)`` table of PROTOCOL.md as
    {Name: (S, A, [(offset, type, field), ...])}."""
    out = {}
    text = SPEC.read_text()
    for m in re.finditer(r"^### `(\w+)` \((\d+) bytes, alignment (\d+)\)\n(.*?)(?=^#|\Z)", text, flags=re.M | re.S):
        table = re.search(r"^\|.*?(?=^[^|])", m.group(4), flags=re.M | re.S)  # the first table
        assert table is not None, m.group(1)
        rows = re.findall(r"^\| (\d+) \| ([\w ]+?) \| `(\w+)` \|", table.group(0), flags=re.M)
        out[m.group(1)] = (int(m.group(2)), int(m.group(3)), [(int(o), t, f) for o, t, f in rows])
    return out


def spec_table(heading: str) -> List[Tuple[str, ...]]:
    """The rows of the first markdown table after the line ``heading`` in PROTOCOL.md."""
    text = SPEC.read_text()
    start = text.index(heading)
    rows = []
    for line in text[start:].splitlines()[1:]:
        if not line.startswith("|"):
            if rows:
                break
            continue
        cells = tuple(c.strip() for c in line.strip().strip("|").split("|"))
        if set(cells[0]) <= set("-: ") or cells[0] in ("bit", "code", "offset"):
            continue
        rows.append(cells)
    return rows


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
        ("daemon", wire.QoS.DAEMON),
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
                "MAX_NODES",
            )
        )
        assert ours == theirs, name
        assert r["ENABLE_SAFE_OVERFLOW"] is wire.QoS.SAFE_OVERFLOW
    assert int(q["event"]["MAX_NOTIFIERS"]) == wire.QoS.EVENT_MAX_NOTIFIERS
    assert int(q["event"]["MAX_LISTENERS"]) == wire.QoS.EVENT_MAX_LISTENERS
    assert int(q["event"]["MAX_NODES"]) == wire.QoS.EVENT_MAX_NODES


needs_crate = pytest.mark.skipif(not (PROTO / "lib.rs").exists(), reason="needs the repository's proto/src")


def rust_value(v: str) -> int:
    """A Rust integer constant expression of lib.rs: a number (``_`` separators, hex) or a
    shift such as ``1 << 3``."""
    a, _, b = v.partition("<<")
    a = int(a.strip().replace("_", ""), 0)
    return a << int(b.strip()) if b else a


def rust_module(module: str) -> Dict[str, int]:
    """The integer ``pub const NAME: TYPE = VALUE;`` of ``pub mod module { ... }`` in lib.rs."""
    text = (PROTO / "lib.rs").read_text()
    m = re.search(r"^pub mod %s \{(.*?)^\}" % module, text, flags=re.S | re.M)
    assert m is not None, f"no `pub mod {module}` in proto/src/lib.rs"
    found = re.findall(r"pub const (\w+): (?:u32|u64|usize) = ([^;]+);", m.group(1))
    return {k: rust_value(v) for k, v in found}


def rust_str_array(text: str, name: str) -> List[str]:
    """The strings of ``pub const name: [&str; N] = [...]``."""
    m = re.search(r"pub const %s: \[&str; (\d+)\] = \[(.*?)\];" % name, text, flags=re.S)
    assert m is not None, name
    items = re.findall(r'"([^"]*)"', m.group(2))
    assert len(items) == int(m.group(1)), name
    return items


def rust_statuses() -> List[Tuple[str, int, str]]:
    """(variant, code, name) of every ``Status``, in declaration order."""
    text = (PROTO / "lib.rs").read_text()
    body = re.search(r"pub enum Status \{(.*?)^\}", text, flags=re.S | re.M).group(1)
    codes = re.findall(r"^\s*(\w+) = (\d+),", body, flags=re.M)
    names = dict(re.findall(r'Status::(\w+) => "(\w+)"', text))
    all_order = re.search(r"pub const ALL: \[Status; (\d+)\] = \[(.*?)\];", text, flags=re.S)
    assert [v for v, _ in codes] == re.findall(r"Status::(\w+)", all_order.group(2))
    assert len(codes) == int(all_order.group(1))
    return [(v, int(c), names[v]) for v, c in codes]


@needs_crate
def test_type_names_and_constants_match_the_protocol_crate() -> None:
    text = (PROTO / "lib.rs").read_text()
    # `#[type_name("...")]`, or inside `#[cfg_attr(feature = "ipc", ..., type_name("..."))]`.
    names = set(re.findall(r'\btype_name\("([^"]+)"\)', text))
    assert names == {
        t.type_name()
        for t in (
            wire.MeshHeader,
            wire.StateHeader,
            wire.VertexCorrection,
            wire.CorrectionsHeader,
            wire.Stats,
            wire.DaemonInfo,
        )
    }
    assert rust_module("event") == {
        "MESH_SENT": wire.MESH_SENT,
        "STATE_SENT": wire.STATE_SENT,
        "CORRECTIONS_SENT": wire.CORRECTIONS_SENT,
        "STATS_REQUEST": wire.STATS_REQUEST,
        "STATS_SENT": wire.STATS_SENT,
        "MAX": wire.EVENT_ID_MAX,
    }
    assert int(re.search(r"pub const PROTOCOL_VERSION: u32 = (\d+);", text).group(1)) == wire.PROTOCOL_VERSION
    assert int(re.search(r"pub const REASON_LEN: usize = (\d+);", text).group(1)) == wire.REASON_LEN
    assert re.search(r'pub const MAGIC: u32 = u32::from_le_bytes\(\*b"UNTG"\);', text)
    assert wire.MAGIC == int.from_bytes(b"UNTG", "little")
    assert re.search(r"pub const MESH_ACK_FRAME: u64 = u64::MAX;", text)
    assert wire.MESH_ACK_FRAME == 2**64 - 1
    assert rust_str_array(text, "PATH_KINDS") == wire.PATH_KINDS


@needs_crate
def test_flag_bits_match_the_protocol_crate() -> None:
    assert rust_module("flags") == {
        "INSIDE": wire.FLAG_INSIDE,
        "NEAR_PATH": wire.FLAG_NEAR_PATH,
        "BOUNDARY_PUSH": wire.FLAG_BOUNDARY_PUSH,
        "SETTLING": wire.FLAG_SETTLING,
    }
    # Every FLAG_* of the Python module is one of the crate's.
    ours = {k[len("FLAG_") :]: v for k, v in vars(wire).items() if k.startswith("FLAG_")}
    assert ours == rust_module("flags")


@needs_crate
def test_status_codes_and_names_match_the_protocol_crate() -> None:
    statuses = rust_statuses()
    assert [c for _, c, _ in statuses] == list(range(len(statuses)))
    assert {c: n for _, c, n in statuses} == wire.STATUS_NAMES
    for _, c, n in statuses:
        assert wire.status_name(c) == n
    assert wire.status_name(len(statuses)) == str(len(statuses))  # a code from a newer daemon


@needs_crate
def test_timing_slots_match_the_protocol_crate() -> None:
    text = (PROTO / "lib.rs").read_text()
    slots = rust_module("timing")
    names = rust_str_array(text, "NAMES")
    assert names == wire.TIMINGS
    assert sorted(slots.values()) == list(range(len(wire.TIMINGS)))
    for const, index in slots.items():
        assert wire.TIMINGS[index] == const.lower(), const
    # The report names its timings by these slots.
    assert len(wire.TIMINGS) * 4 == wire.CorrectionsHeader.timings_ms.size


@needs_crate
def test_units_self_contact_mass_and_uv_modes_match_the_protocol_crate() -> None:
    assert rust_module("units") == {"RESPONSE": wire.UNITS_RESPONSE, "PHYSICAL": wire.UNITS_PHYSICAL}
    assert {v: k.lower() for k, v in rust_module("units").items()} == wire.UNITS_NAMES
    for code, name in wire.UNITS_NAMES.items():
        assert wire.units_name(code) == name
    assert rust_module("self_contact") == {
        "SIMULATOR": wire.SELF_CONTACT_SIMULATOR,
        "DAEMON": wire.SELF_CONTACT_DAEMON,
    }
    assert {k.lower(): v for k, v in rust_module("self_contact").items()} == wire.SELF_CONTACT_NAMES
    assert rust_module("mass_mode") == {
        "NONE": wire.MASS_NONE,
        "UNIFORM": wire.MASS_UNIFORM,
        "PER_VERTEX": wire.MASS_PER_VERTEX,
    }
    assert rust_module("uv_mode") == {"PER_VERTEX": wire.UV_PER_VERTEX, "PER_CORNER": wire.UV_PER_CORNER}


def test_layouts() -> None:
    assert ctypes.sizeof(wire.MeshHeader) == 64
    assert ctypes.sizeof(wire.StateHeader) == 48
    assert ctypes.sizeof(wire.VertexCorrection) == 40 == wire.CORRECTION_DTYPE.itemsize
    assert ctypes.alignment(wire.VertexCorrection) == 4
    assert ctypes.sizeof(wire.CorrectionsHeader) == 352
    assert ctypes.sizeof(wire.Stats) == 96
    assert ctypes.sizeof(wire.DaemonInfo) == 16 and wire.DaemonInfo.max_clients.offset == 8
    assert wire.MeshHeader.mass_mode.offset == 40
    assert wire.MeshHeader.mass.offset == 44
    assert wire.MeshHeader.dt.offset == 48
    assert wire.MeshHeader.thickness.offset == 52
    assert wire.MeshHeader.self_contact.offset == 56
    assert wire.MeshHeader.client_id.offset == 60
    assert wire.StateHeader.dt.offset == 40 and wire.StateHeader.client_id.offset == 44
    assert wire.VertexCorrection.velocity.offset == 12
    assert wire.VertexCorrection.displacement.offset == 24
    assert wire.VertexCorrection.flags.offset == 36
    assert wire.CorrectionsHeader.units.offset == 256
    assert wire.CorrectionsHeader.dt.offset == 260
    assert wire.CorrectionsHeader.tracked_paths.offset == 264
    assert wire.CorrectionsHeader.shrinking_paths.offset == 268
    assert wire.CorrectionsHeader.stalled_paths.offset == 272
    assert wire.CorrectionsHeader.oldest_path_frames.offset == 276
    assert wire.CorrectionsHeader.settling_vertices.offset == 280
    assert wire.CorrectionsHeader.max_step.offset == 284
    assert wire.CorrectionsHeader.kept_apart.offset == 288
    assert wire.CorrectionsHeader.answer.offset == 292
    assert wire.CorrectionsHeader.reserved.offset == 296
    assert wire.MAGIC.to_bytes(4, "little") == b"UNTG"
    assert wire.PROTOCOL_VERSION == 5
    assert (wire.SELF_CONTACT_SIMULATOR, wire.SELF_CONTACT_DAEMON) == (0, 1)
    assert wire.status_name(12) == "bad_physics"
    assert wire.status_name(99) == "99"
    assert (wire.units_name(0), wire.units_name(1), wire.units_name(7)) == ("response", "physical", "7")
    assert (wire.MASS_NONE, wire.MASS_UNIFORM, wire.MASS_PER_VERTEX) == (0, 1, 2)
    flags = [wire.FLAG_INSIDE, wire.FLAG_NEAR_PATH, wire.FLAG_BOUNDARY_PUSH, wire.FLAG_SETTLING]
    assert flags == [1, 2, 4, 8]


@needs_spec
@pytest.mark.parametrize(
    "cls", [wire.MeshHeader, wire.StateHeader, wire.VertexCorrection, wire.CorrectionsHeader, wire.Stats, wire.DaemonInfo]
)
def test_every_field_has_the_offset_and_type_of_protocol_md(cls) -> None:
    name = cls.type_name().split("::")[1]
    size, align, rows = spec_types()[name]
    assert (ctypes.sizeof(cls), ctypes.alignment(cls)) == (size, align)
    ours = [(f, getattr(cls, f).offset, t) for f, t in cls._fields_]
    assert [f for f, _, _ in ours] == [f for _, _, f in rows], "fields or their order differ"
    for (field, offset, ctype), (spec_offset, spec_type, _) in zip(ours, rows):
        base, _, count = spec_type.partition(" x ")
        n = int(count or 1)
        assert offset == spec_offset, field
        assert ctypes.sizeof(ctype) == _TYPE_SIZES[base] * n, field
        element = ctype._type_ if n > 1 else ctype
        assert element is _CTYPES[base], field
    # The rows tile the structure: each field ends where the next begins, the last at the end.
    ends = [o + _TYPE_SIZES[t.partition(" x ")[0]] * int(t.partition(" x ")[2] or 1) for o, t, _ in rows]
    assert [o for o, _, _ in rows[1:]] + [size] == ends


@needs_spec
def test_correction_dtype_is_the_one_protocol_md_gives() -> None:
    text = SPEC.read_text()
    literal = re.search(r"As a numpy structured dtype:\n`(\[.*?\])`", text, flags=re.S)
    assert literal is not None
    assert np.dtype(ast.literal_eval(literal.group(1))) == wire.CORRECTION_DTYPE
    for _, _, field in spec_types()["VertexCorrection"][2]:
        assert wire.CORRECTION_DTYPE.fields[field][1] == getattr(wire.VertexCorrection, field).offset


@needs_spec
def test_status_codes_and_flag_bits_are_the_ones_of_protocol_md() -> None:
    statuses = {int(code): name.strip("`") for code, name, *_ in spec_table("## Status codes")}
    assert statuses == wire.STATUS_NAMES
    bits = {name.strip("`"): int(value) for bit, value, name, *_ in spec_table("**Flag bits**") if value}
    assert bits == {
        "INSIDE": wire.FLAG_INSIDE,
        "NEAR_PATH": wire.FLAG_NEAR_PATH,
        "BOUNDARY_PUSH": wire.FLAG_BOUNDARY_PUSH,
        "SETTLING": wire.FLAG_SETTLING,
    }
    assert re.search(r"^# The untangle sidecar protocol, version (\d+)$", SPEC.read_text(), flags=re.M).group(1) == str(
        wire.PROTOCOL_VERSION
    )


@pytest.mark.skipif(not (PROTO / "services.rs").exists(), reason="needs the repository's proto/src")
def test_daemon_node_name_matches_the_protocol_crate() -> None:
    text = (PROTO / "services.rs").read_text()
    m = re.search(r'pub const DAEMON_NODE_NAME: &str = "([^"]*)";', text)
    assert m is not None, "DAEMON_NODE_NAME not found in proto/src/services.rs"
    assert wire.DAEMON_NODE_NAME == m.group(1)


@pytest.mark.skipif(not (PROTO / "lib.rs").exists(), reason="needs the repository's proto/src")
def test_answer_kinds_match_the_protocol_crate() -> None:
    text = (PROTO / "lib.rs").read_text()
    body = re.search(r"pub mod answer \{(.*?)\n\}", text, re.S)
    assert body is not None, "pub mod answer not found in proto/src/lib.rs"
    consts = dict(re.findall(r"pub const (\w+): u32 = (\d+);", body.group(1)))
    assert consts == {"FRAME": str(wire.ANSWER_FRAME), "MESH": str(wire.ANSWER_MESH)}
