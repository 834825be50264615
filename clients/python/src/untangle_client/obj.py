"""Reading a cloth mesh from a Wavefront OBJ file, in the form :meth:`Client.set_mesh` takes.

Only ``v``, ``vt`` and ``f`` lines make the mesh. Each face corner keeps its own uv index
(``f v/vt`` or ``f v/vt/vn``), so a face may index its uvs differently from its positions (a uv
seam); the mesh is therefore given with per-corner uvs::

    m = untangle_client.read_obj("cloth.obj")
    client.set_mesh(m.triangles, m.uv, uv_indices=m.uv_indices, vertex_count=m.vertex_count)
    client.step(m.positions, frame=0)

Faces with more than three corners are split into a fan from their first corner (exact for the
convex polygons exporters write). Indices may be positive (1-based) or negative (counting back
from the last ``v`` or ``vt`` before the face). Normals (``vn`` and a corner's third index) are
checked to be numbers and otherwise ignored, as are ``o``, ``g``, ``s``, ``usemtl``,
``mtllib``, ``l``, ``p`` and other statements; ``#`` starts a comment and a line ending in
``\\`` continues on the next one. This is the reading of ``untangle analyze``.
"""

from __future__ import annotations

import math
import os
from typing import List, NamedTuple, Optional, Tuple, Union

import numpy as np

__all__ = ["ObjError", "ObjMesh", "read_obj", "parse_obj"]


class ObjError(ValueError):
    """An OBJ file that does not make a cloth mesh; ``line`` is the 1-based line (None when the
    problem is the whole file, such as no faces)."""

    def __init__(self, source: str, line: Optional[int], message: str) -> None:
        where = f"{source}:{line}" if line is not None else source
        super().__init__(f"{where}: {message}")
        self.source = source
        self.line = line
        self.message = message


class ObjMesh(NamedTuple):
    """A mesh read from an OBJ file.

    Attributes:
        positions: (V, 3) float32, one ``v`` line each: the first frame's positions.
        triangles: (T, 3) uint32 vertex indices (0-based), faces split into triangles.
        uv: (U, 2) float32, one ``vt`` line each: the uv table.
        uv_indices: (T, 3) uint32 indices into ``uv``, one per triangle corner.
    """

    positions: np.ndarray
    triangles: np.ndarray
    uv: np.ndarray
    uv_indices: np.ndarray

    @property
    def vertex_count(self) -> int:
        """Number of vertices (``v`` lines)."""
        return int(self.positions.shape[0])


def read_obj(path: Union[str, "os.PathLike[str]"]) -> ObjMesh:
    """Reads an OBJ file into an :class:`ObjMesh`.

    Raises:
        ObjError: (a ``ValueError``) a line that cannot be read (its number and what is wrong
            are in the message and in ``.line``), a face without uvs, an index out of range, a
            coordinate that is not finite, or a file without faces.
        OSError: the file cannot be opened.
    """
    with open(path, "rb") as f:
        data = f.read()
    return parse_obj(data.decode("utf-8", errors="replace"), source=os.fspath(path))


def parse_obj(text: str, source: str = "<obj>") -> ObjMesh:
    """Parses OBJ text (see :func:`read_obj`); ``source`` names it in error messages."""
    positions: List[Tuple[float, float, float]] = []
    uvs: List[Tuple[float, float]] = []
    v_line: List[int] = []
    vt_line: List[int] = []
    tri_v: List[Tuple[int, int, int]] = []
    tri_vt: List[Tuple[int, int, int]] = []
    tri_line: List[int] = []

    def fail(line: Optional[int], message: str) -> ObjError:
        return ObjError(source, line, message)

    def number(token: str, line: int, what: str) -> float:
        try:
            if "_" in token:  # Python's float() takes digit separators; OBJ has none
                raise ValueError(token)
            x = float(token)
        except ValueError:
            raise fail(line, f"{what} `{token}` is not a number") from None
        if not math.isfinite(x):
            raise fail(line, f"{what} `{token}` is not finite")
        return x

    def index(token: str, count: int, what: str, whats: str, line: int) -> Optional[int]:
        """A 1-based or negative index to 0-based; None for an empty field (``v//vn``)."""
        if token == "":
            return None
        try:
            if "_" in token:
                raise ValueError(token)
            i = int(token)
        except ValueError:
            raise fail(line, f"{what} index `{token}` is not an integer") from None
        if i == 0:
            raise fail(line, f"{what} index 0 is invalid: OBJ indices start at 1 (or count back from -1)")
        if i > 0:
            return i - 1
        if -i > count:
            raise fail(
                line, f"face refers to {what} {i} (relative) but only {count} {whats} are defined before this line"
            )
        return count + i

    for start, content in _logical_lines(text):
        content = content.split("#", 1)[0]
        tokens = content.split()
        if not tokens:
            continue
        keyword, rest = tokens[0], tokens[1:]
        if keyword == "v":
            if len(rest) < 3:
                raise fail(start, f"`v` needs 3 coordinates (x y z), found {len(rest)}")
            x, y, z = (number(t, start, "vertex coordinate") for t in rest[:3])
            for t in rest[3:]:  # an optional w, or vertex colours: still numbers
                number(t, start, "vertex value")
            positions.append((x, y, z))
            v_line.append(start)
        elif keyword == "vt":
            if not rest:
                raise fail(start, "`vt` needs texture coordinates (u v)")
            values = [number(t, start, "texture coordinate") for t in rest]
            uvs.append((values[0], values[1] if len(values) > 1 else 0.0))
            vt_line.append(start)
        elif keyword == "f":
            if len(rest) < 3:
                raise fail(start, f"face has {len(rest)} corner{'' if len(rest) == 1 else 's'}; a face needs at least 3")
            corners = []
            for t in rest:
                parts = t.split("/")
                if len(parts) > 3:
                    raise fail(start, f"face corner `{t}` has more than three indices (expected v, v/vt or v/vt/vn)")
                v = index(parts[0], len(positions), "vertex", "vertices", start)
                if v is None:
                    raise fail(start, f"face corner `{t}` has no vertex index")
                vt = index(parts[1], len(uvs), "texture coordinate", "texture coordinates", start) if len(parts) > 1 else None
                if vt is None:
                    raise fail(
                        start,
                        f"face corner `{t}` has no texture coordinate: the daemon needs the uv of every "
                        "corner (write faces as `f v/vt` or `f v/vt/vn`)",
                    )
                if len(parts) > 2 and parts[2] != "":
                    try:
                        int(parts[2])
                    except ValueError:
                        raise fail(start, f"normal index `{parts[2]}` is not an integer") from None
                corners.append((v, vt))
            for k in range(1, len(corners) - 1):
                a, b, c = corners[0], corners[k], corners[k + 1]
                tri_v.append((a[0], b[0], c[0]))
                tri_vt.append((a[1], b[1], c[1]))
                tri_line.append(start)
        elif keyword in ("vn", "vp"):
            for t in rest:
                number(t, start, f"`{keyword}` value")
        # Grouping, materials, smoothing, lines, points, free-form geometry: not cloth.

    if not tri_v:
        raise fail(None, "no faces (`f` lines): nothing to send")
    nv, nuv = len(positions), len(uvs)
    for t, (vs, vts) in enumerate(zip(tri_v, tri_vt)):
        for v in vs:
            if v >= nv:
                raise fail(tri_line[t], f"face refers to vertex {v + 1} but only {nv} vertices are defined")
        for u in vts:
            if u >= nuv:
                raise fail(
                    tri_line[t], f"face refers to texture coordinate {u + 1} but only {nuv} are defined (`vt` lines)"
                )
    if nv > 0xFFFF_FFFF or nuv > 0xFFFF_FFFF:
        raise fail(None, f"{nv} vertices and {nuv} uvs: more than the protocol's u32 indices hold")
    with np.errstate(over="ignore"):  # checked below
        out = ObjMesh(
            positions=np.asarray(positions, dtype=np.float64).reshape(-1, 3).astype(np.float32),
            triangles=np.asarray(tri_v, dtype=np.uint32).reshape(-1, 3),
            uv=np.asarray(uvs, dtype=np.float64).reshape(-1, 2).astype(np.float32),
            uv_indices=np.asarray(tri_vt, dtype=np.uint32).reshape(-1, 3),
        )
    # Finite as read, but too large for float32 (the protocol's precision).
    for values, lines, what in ((out.positions, v_line, "vertex"), (out.uv, vt_line, "texture coordinate")):
        bad = np.flatnonzero(~np.isfinite(values).all(axis=1))
        if bad.size:
            raise fail(lines[int(bad[0])], f"{what} does not fit float32 (larger than 3.4e38)")
    return out


def _logical_lines(text: str):
    """(first line number, text) of each logical line, ``\\`` continuations joined."""
    pending: List[str] = []
    start = 1
    lines = text.split("\n")
    if lines and lines[-1] == "":
        lines.pop()  # the newline that ends the last line
    for i, line in enumerate(lines, 1):
        line = line.rstrip("\r")
        if not pending:
            start = i
        if line.endswith("\\"):
            pending.append(line[:-1])
            continue
        pending.append(line)
        yield start, " ".join(pending)
        pending = []
    if pending:
        yield start, " ".join(pending)
