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
    assert int(re.search(r"pub const PROTOCOL_VERSION: u32 = (\d+);", text).group(1)) == wire.PROTOCOL_VERSION

    def consts(module: str) -> Dict[str, int]:
        body = re.search(r"pub mod %s \{(.*?)\n\}" % module, text, flags=re.S).group(1)
        found = re.findall(r"pub const (\w+): u32 = ([^;]+);", body)
        def value(v: str) -> int:  # a number, or a shift such as "1 << 3"
            a, _, b = v.partition("<<")
            return int(a) << int(b) if b else int(a)

        return {k: value(v) for k, v in found}

    assert consts("flags") == {
        "INSIDE": wire.FLAG_INSIDE,
        "NEAR_PATH": wire.FLAG_NEAR_PATH,
        "BOUNDARY_PUSH": wire.FLAG_BOUNDARY_PUSH,
        "SETTLING": wire.FLAG_SETTLING,
    }
    assert consts("mass_mode") == {
        "NONE": wire.MASS_NONE,
        "UNIFORM": wire.MASS_UNIFORM,
        "PER_VERTEX": wire.MASS_PER_VERTEX,
    }
    assert consts("units") == {"RESPONSE": wire.UNITS_RESPONSE, "PHYSICAL": wire.UNITS_PHYSICAL}
    assert consts("self_contact") == {
        "SIMULATOR": wire.SELF_CONTACT_SIMULATOR,
        "DAEMON": wire.SELF_CONTACT_DAEMON,
    }
    assert consts("uv_mode") == {"PER_VERTEX": wire.UV_PER_VERTEX, "PER_CORNER": wire.UV_PER_CORNER}


def test_layouts() -> None:
    assert ctypes.sizeof(wire.MeshHeader) == 64
    assert ctypes.sizeof(wire.StateHeader) == 48
    assert ctypes.sizeof(wire.VertexCorrection) == 40 == wire.CORRECTION_DTYPE.itemsize
    assert ctypes.alignment(wire.VertexCorrection) == 4
    assert ctypes.sizeof(wire.CorrectionsHeader) == 352
    assert ctypes.sizeof(wire.Stats) == 96
    assert wire.MeshHeader.mass_mode.offset == 40
    assert wire.MeshHeader.mass.offset == 44
    assert wire.MeshHeader.dt.offset == 48
    assert wire.MeshHeader.thickness.offset == 52
    assert wire.MeshHeader.self_contact.offset == 56
    assert wire.MeshHeader.reserved.offset == 60
    assert wire.StateHeader.dt.offset == 40 and wire.StateHeader.reserved.offset == 44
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
    assert wire.CorrectionsHeader.reserved0.offset == 292
    assert wire.CorrectionsHeader.reserved.offset == 296
    assert wire.MAGIC.to_bytes(4, "little") == b"UNTG"
    assert wire.PROTOCOL_VERSION == 3
    assert (wire.SELF_CONTACT_SIMULATOR, wire.SELF_CONTACT_DAEMON) == (0, 1)
    assert wire.status_name(12) == "bad_physics"
    assert wire.status_name(99) == "99"
    assert (wire.units_name(0), wire.units_name(1), wire.units_name(7)) == ("response", "physical", "7")
    assert (wire.MASS_NONE, wire.MASS_UNIFORM, wire.MASS_PER_VERTEX) == (0, 1, 2)
    flags = [wire.FLAG_INSIDE, wire.FLAG_NEAR_PATH, wire.FLAG_BOUNDARY_PUSH, wire.FLAG_SETTLING]
    assert flags == [1, 2, 4, 8]


@needs_spec
@pytest.mark.parametrize(
    "cls", [wire.MeshHeader, wire.StateHeader, wire.VertexCorrection, wire.CorrectionsHeader, wire.Stats]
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
