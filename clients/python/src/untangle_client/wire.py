"""Wire types of the untangle protocol, version 5 (``proto/PROTOCOL.md``), as ``ctypes`` layouts.

Every structure has the ``#[repr(C)]`` layout of its Rust twin in ``untangle-proto`` and the
same iceoryx2 type name (``type_name()``), so the services the daemon creates can be opened from
Python. Sizes are checked at import time.
"""

from __future__ import annotations

import ctypes
from typing import Dict, List

import numpy as np

MAGIC: int = 0x47544E55
"""``b"UNTG"`` read as a little-endian u32: the first four bytes of every header."""
PROTOCOL_VERSION: int = 5
MESH_ACK_FRAME: int = 0xFFFF_FFFF_FFFF_FFFF
"""``frame`` of the corrections sample that answers a mesh."""
REASON_LEN: int = 128
PATH_KINDS: List[str] = ["CLOSED", "LL", "BLI", "BLB", "BB", "BI", "II"]
TIMINGS: List[str] = [
    "load",
    "broad_phase",
    "narrow_phase",
    "paths",
    "regions",
    "response",
    "analysis_total",
    "daemon_total",
]

UV_PER_VERTEX: int = 0
UV_PER_CORNER: int = 1

# How a mesh gives its vertex masses (``MeshHeader.mass_mode``).
MASS_NONE: int = 0
MASS_UNIFORM: int = 1
MASS_PER_VERTEX: int = 2

# Who keeps the cloth from passing through itself (``MeshHeader.self_contact``): the simulator
# (it has self-collision of its own), or the daemon (it pushes apart vertices about to come
# closer than the thickness to a triangle of the cloth).
SELF_CONTACT_SIMULATOR: int = 0
SELF_CONTACT_DAEMON: int = 1
SELF_CONTACT_NAMES: Dict[str, int] = {"simulator": SELF_CONTACT_SIMULATOR, "daemon": SELF_CONTACT_DAEMON}

# What the corrections of an answer are measured in (``CorrectionsHeader.units``).
UNITS_RESPONSE: int = 0
UNITS_PHYSICAL: int = 1
UNITS_NAMES: Dict[int, str] = {UNITS_RESPONSE: "response", UNITS_PHYSICAL: "physical"}

# Event ids (each on one event service).
MESH_SENT: int = 1
STATE_SENT: int = 2
CORRECTIONS_SENT: int = 3
STATS_REQUEST: int = 4
STATS_SENT: int = 5
EVENT_ID_MAX: int = 7

# Flag bits of a vertex correction: any nonzero value means "switch CCD off here".
FLAG_INSIDE: int = 1 << 0
FLAG_NEAR_PATH: int = 1 << 1
FLAG_BOUNDARY_PUSH: int = 1 << 2
FLAG_SETTLING: int = 1 << 3

STATUS_NAMES: Dict[int, str] = {
    0: "ok",
    1: "bad_magic",
    2: "bad_version",
    3: "unknown_generation",
    4: "vertex_count_mismatch",
    5: "payload_size_mismatch",
    6: "non_finite",
    7: "index_out_of_range",
    8: "mesh_too_large",
    9: "invalid_mesh",
    10: "analysis_failed",
    11: "bad_uv_mode",
    12: "bad_physics",
    13: "bad_generation",
    14: "too_many_clients",
}

# What a corrections sample answers (``CorrectionsHeader.answer``, ``untangle_proto::answer``).
ANSWER_FRAME: int = 1
ANSWER_MESH: int = 2


def status_name(code: int) -> str:
    """The protocol's name of status ``code``; an unknown code (newer daemon) as its number."""
    return STATUS_NAMES.get(code, str(code))


def units_name(code: int) -> str:
    """``"response"`` or ``"physical"``; an unknown code (newer daemon) as its number."""
    return UNITS_NAMES.get(code, str(code))


class MeshHeader(ctypes.Structure):
    """User header of ``untangle/S/mesh`` (64 bytes)."""

    _fields_ = [
        ("magic", ctypes.c_uint32),
        ("version", ctypes.c_uint32),
        ("generation", ctypes.c_uint64),
        ("frame", ctypes.c_uint64),
        ("vertex_count", ctypes.c_uint32),
        ("triangle_count", ctypes.c_uint32),
        ("uv_count", ctypes.c_uint32),
        ("uv_mode", ctypes.c_uint32),
        ("mass_mode", ctypes.c_uint32),
        ("mass", ctypes.c_float),
        ("dt", ctypes.c_float),
        ("thickness", ctypes.c_float),
        ("self_contact", ctypes.c_uint32),
        ("client_id", ctypes.c_uint32),
    ]

    @staticmethod
    def type_name() -> str:
        """The iceoryx2 type name the daemon registered."""
        return "untangle::MeshHeader"


class StateHeader(ctypes.Structure):
    """User header of ``untangle/S/state`` (48 bytes)."""

    _fields_ = [
        ("magic", ctypes.c_uint32),
        ("version", ctypes.c_uint32),
        ("generation", ctypes.c_uint64),
        ("frame", ctypes.c_uint64),
        ("vertex_count", ctypes.c_uint32),
        ("sequence", ctypes.c_uint32),
        ("client_time_ns", ctypes.c_uint64),
        ("dt", ctypes.c_float),
        ("client_id", ctypes.c_uint32),
    ]

    @staticmethod
    def type_name() -> str:
        """The iceoryx2 type name the daemon registered."""
        return "untangle::StateHeader"


class VertexCorrection(ctypes.Structure):
    """One element of the corrections payload (40 bytes, alignment 4)."""

    _fields_ = [
        ("force", ctypes.c_float * 3),
        ("velocity", ctypes.c_float * 3),
        ("displacement", ctypes.c_float * 3),
        ("flags", ctypes.c_uint32),
    ]

    @staticmethod
    def type_name() -> str:
        """The iceoryx2 type name the daemon registered."""
        return "untangle::VertexCorrection"


class CorrectionsHeader(ctypes.Structure):
    """User header of ``untangle/S/corrections`` (352 bytes)."""

    _fields_ = [
        ("magic", ctypes.c_uint32),
        ("version", ctypes.c_uint32),
        ("generation", ctypes.c_uint64),
        ("frame", ctypes.c_uint64),
        ("status", ctypes.c_uint32),
        ("vertex_count", ctypes.c_uint32),
        ("intersecting_pairs", ctypes.c_uint32),
        ("segments", ctypes.c_uint32),
        ("path_counts", ctypes.c_uint32 * 8),
        ("flagged_vertices", ctypes.c_uint32),
        ("reason_len", ctypes.c_uint32),
        ("client_time_ns", ctypes.c_uint64),
        ("frames_skipped", ctypes.c_uint64),
        ("timings_ms", ctypes.c_float * 8),
        ("reason", ctypes.c_uint8 * REASON_LEN),
        ("units", ctypes.c_uint32),
        ("dt", ctypes.c_float),
        ("tracked_paths", ctypes.c_uint32),
        ("shrinking_paths", ctypes.c_uint32),
        ("stalled_paths", ctypes.c_uint32),
        ("oldest_path_frames", ctypes.c_uint32),
        ("settling_vertices", ctypes.c_uint32),
        ("max_step", ctypes.c_float),
        ("kept_apart", ctypes.c_uint32),
        ("answer", ctypes.c_uint32),
        ("reserved", ctypes.c_uint64 * 7),
    ]

    @staticmethod
    def type_name() -> str:
        """The iceoryx2 type name the daemon registered."""
        return "untangle::CorrectionsHeader"

    def reason_text(self) -> str:
        """The reason text (lossy on invalid UTF-8)."""
        n = min(int(self.reason_len), REASON_LEN)
        return bytes(self.reason[:n]).decode("utf-8", errors="replace")


class Stats(ctypes.Structure):
    """Payload of ``untangle/S/stats`` (96 bytes): the daemon's counters."""

    _fields_ = [
        ("magic", ctypes.c_uint32),
        ("version", ctypes.c_uint32),
        ("generation", ctypes.c_uint64),
        ("frame", ctypes.c_uint64),
        ("frames_in", ctypes.c_uint64),
        ("answered", ctypes.c_uint64),
        ("skipped", ctypes.c_uint64),
        ("bad", ctypes.c_uint64),
        ("meshes_in", ctypes.c_uint64),
        ("meshes_bad", ctypes.c_uint64),
        ("dead_nodes_cleaned", ctypes.c_uint64),
        ("uptime_ms", ctypes.c_uint64),
        ("reserved", ctypes.c_uint64),
    ]

    @staticmethod
    def type_name() -> str:
        """The iceoryx2 type name the daemon registered."""
        return "untangle::Stats"

    def as_dict(self) -> Dict[str, int]:
        """The counters by name (without magic, version and reserved)."""
        skip = {"magic", "version", "reserved"}
        return {name: int(getattr(self, name)) for name, _ in self._fields_ if name not in skip}


class DaemonInfo(ctypes.Structure):
    """Payload of ``untangle/S/daemon`` (16 bytes): the daemon's announcement. The service admits
    one publisher, the daemon's; the node that sent it is the one whose answers count."""

    _fields_ = [
        ("magic", ctypes.c_uint32),
        ("version", ctypes.c_uint32),
        ("max_clients", ctypes.c_uint32),
        ("reserved", ctypes.c_uint32),
    ]

    @staticmethod
    def type_name() -> str:
        """The iceoryx2 type name the daemon registered."""
        return "untangle::DaemonInfo"


CORRECTION_DTYPE = np.dtype(
    [
        ("force", "<f4", (3,)),
        ("velocity", "<f4", (3,)),
        ("displacement", "<f4", (3,)),
        ("flags", "<u4"),
    ]
)
"""numpy twin of :class:`VertexCorrection`."""


# The daemon's node name (``proto/src/services.rs``), for people listing a session's nodes. It
# is not trusted: answers count only from the node that announced itself on ``untangle/S/daemon``.
DAEMON_NODE_NAME: str = "untangle-daemon"


class QoS:
    """Quality of service of each service (``proto/src/qos.rs``); opening requires exactly these."""

    # (max_publishers, max_subscribers, history, subscriber buffer, borrowed per subscriber,
    # max_nodes)
    MESH = (128, 1, 0, 2, 1, 136)
    STATE = (128, 1, 0, 2, 2, 136)
    CORRECTIONS = (1, 1, 0, 4, 2, 4)
    STATS = (1, 1, 1, 2, 1, 4)
    DAEMON = (1, 136, 1, 1, 1, 136)
    SAFE_OVERFLOW = True
    EVENT_MAX_NOTIFIERS = 136
    EVENT_MAX_LISTENERS = 8
    EVENT_MAX_NODES = 136
    EVENT_ID_MAX_VALUE = EVENT_ID_MAX


def _check_layouts() -> None:
    expected = {
        MeshHeader: (64, 8),
        StateHeader: (48, 8),
        VertexCorrection: (40, 4),
        CorrectionsHeader: (352, 8),
        Stats: (96, 8),
        DaemonInfo: (16, 4),
    }
    for t, (size, align) in expected.items():
        got = (ctypes.sizeof(t), ctypes.alignment(t))
        if got != (size, align):  # pragma: no cover - a platform whose C layout differs
            raise ImportError(f"{t.__name__} has size/alignment {got}, the protocol says {(size, align)}")
    offsets = [
        (MeshHeader.mass_mode, 40),
        (MeshHeader.thickness, 52),
        (MeshHeader.self_contact, 56),
        (MeshHeader.client_id, 60),
        (StateHeader.client_id, 44),
        (StateHeader.dt, 40),
        (VertexCorrection.velocity, 12),
        (VertexCorrection.flags, 36),
        (CorrectionsHeader.timings_ms, 96),
        (CorrectionsHeader.reason, 128),
        (CorrectionsHeader.units, 256),
        (CorrectionsHeader.max_step, 284),
        (CorrectionsHeader.kept_apart, 288),
        (CorrectionsHeader.answer, 292),
        (CorrectionsHeader.reserved, 296),
    ]
    if any(f.offset != off for f, off in offsets):
        raise ImportError("field offsets differ from PROTOCOL.md")  # pragma: no cover
    if CORRECTION_DTYPE.itemsize != 40 or CORRECTION_DTYPE.fields["flags"][1] != 36:
        raise ImportError("the correction dtype differs from VertexCorrection")  # pragma: no cover


_check_layouts()
