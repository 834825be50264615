"""`untangle_client.read_obj`: OBJ files into the arrays `Client.set_mesh` takes."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import untangle_client as uc

QUAD_AND_PENTAGON = """\
# a quad and a pentagon sharing the edge 2-3, written three ways
o cloth
v 0 0 0
v 1 0 0
v 1 1 0
v 0 1 0
v 2 0 0
v 2 1 0.5
v 1.5 1.5 0.25
vt 0 0
vt 0.5 0
vt 0.5 0.5
vt 0 0.5
vt 1 0
vt 1 0.5
vt 0.75 0.75
vn 0 0 1
usemtl cotton
s off
f 1/1/1 2/2/1 3/3/1 4/4/1
f 2/2 5/5 6/6 \\
  7/7 3/3
"""


def write(tmp_path: Path, text: str, name: str = "mesh.obj") -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


def test_faces_are_split_into_fans_with_their_corner_uvs(tmp_path: Path) -> None:
    m = uc.read_obj(write(tmp_path, QUAD_AND_PENTAGON))
    assert m.positions.dtype == np.float32 and m.positions.shape == (7, 3)
    assert m.triangles.dtype == np.uint32 and m.uv_indices.dtype == np.uint32
    assert m.uv.dtype == np.float32 and m.uv.shape == (7, 2)
    assert m.vertex_count == 7
    # The quad: 2 triangles; the pentagon (continued on the next line): 3, fanned from corner 0.
    assert m.triangles.tolist() == [[0, 1, 2], [0, 2, 3], [1, 4, 5], [1, 5, 6], [1, 6, 2]]
    assert m.uv_indices.tolist() == m.triangles.tolist()
    np.testing.assert_array_equal(m.positions[5], [2, 1, 0.5])
    np.testing.assert_array_equal(m.uv[6], [0.75, 0.75])
    positions, triangles, uv, uv_indices = m  # unpacks as a tuple
    assert positions is m.positions and uv_indices is m.uv_indices


def test_corner_forms_negative_indices_and_seams(tmp_path: Path) -> None:
    text = """\
v 0 0 0
v 1 0 0
v 0 1 0
v 1 1 0
vt 0 0
vt 1 0
vt 0 1
vt 0.6 0.1
vt 0.6 0.6
vt 0.1 0.6
vn 0 0 1
f 1/1 2/2 3/3
f -3/-3/1 -1/-2/1 -2/-1/1
"""
    m = uc.read_obj(write(tmp_path, text))
    assert m.triangles.tolist() == [[0, 1, 2], [1, 3, 2]]
    # The shared vertices 1 and 2 take other uvs in the second face: a seam, kept per corner.
    assert m.uv_indices.tolist() == [[0, 1, 2], [3, 4, 5]]


def test_a_single_texture_coordinate_and_extra_values(tmp_path: Path) -> None:
    text = "v 0 0 0 1\nv 1 0 0 1\nv 0 1 0 1\nvt 0.5\nvt 1 0 0\nvt 0 1\nf 1/1 2/2 3/3\n"
    m = uc.read_obj(write(tmp_path, text))
    np.testing.assert_array_equal(m.uv, [[0.5, 0], [1, 0], [0, 1]])


def test_faces_may_refer_ahead(tmp_path: Path) -> None:
    text = "f 1/1 2/2 3/3\r\nv 0 0 0\r\nv 1 0 0\r\nv 0 1 0\r\nvt 0 0\r\nvt 1 0\r\nvt 0 1\r\n"
    m = uc.read_obj(write(tmp_path, text))
    assert m.triangles.tolist() == [[0, 1, 2]]


@pytest.mark.parametrize(
    "line, message",
    [
        ("v 0 x 0", "vertex coordinate `x` is not a number"),
        ("v 0 0", "`v` needs 3 coordinates (x y z), found 2"),
        ("v 0 nan 0", "vertex coordinate `nan` is not finite"),
        ("v 0 1e39 0", "vertex does not fit float32"),
        ("v 1_0 0 0", "vertex coordinate `1_0` is not a number"),
        ("vt", "`vt` needs texture coordinates"),
        ("vt 0 inf", "texture coordinate `inf` is not finite"),
        ("vn 0 zero 1", "`vn` value `zero` is not a number"),
        ("f 1/1 2/2", "face has 2 corners; a face needs at least 3"),
        ("f 1 2 3", "face corner `1` has no texture coordinate"),
        ("f 1//1 2//1 3//1", "face corner `1//1` has no texture coordinate"),
        ("f 1/1/1/1 2/2 3/3", "more than three indices"),
        ("f 0/1 2/2 3/3", "vertex index 0 is invalid"),
        ("f a/1 2/2 3/3", "vertex index `a` is not an integer"),
        ("f 1/1/n 2/2 3/3", "normal index `n` is not an integer"),
        ("f -9/1 2/2 3/3", "face refers to vertex -9 (relative) but only 3 vertices"),
        ("f 1/1 2/2 9/3", "face refers to vertex 9 but only 3 vertices are defined"),
        ("f 1/1 2/2 3/9", "face refers to texture coordinate 9 but only 3 are defined"),
    ],
)
def test_a_bad_line_is_named(tmp_path: Path, line: str, message: str) -> None:
    # Line 5 is the bad one; every other line of the file is good.
    text = "v 0 0 0\nv 1 0 0\nv 0 1 0\n# comment\n" + line + "\nvt 0 0\nvt 1 0\nvt 0 1\nf 1/1 2/2 3/3\n"
    path = write(tmp_path, text)
    with pytest.raises(uc.ObjError) as e:
        uc.read_obj(path)
    assert e.value.line == 5
    assert str(e.value).startswith(f"{path}:5: ")
    assert message in str(e.value)
    assert isinstance(e.value, ValueError)


def test_a_continued_line_is_named_by_its_first_line(tmp_path: Path) -> None:
    text = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/1 \\\n 2/1 \\\n 7/1\n"
    with pytest.raises(uc.ObjError, match=r":5: face refers to vertex 7") as e:
        uc.read_obj(write(tmp_path, text))
    assert e.value.line == 5


def test_a_file_without_faces_is_an_error(tmp_path: Path) -> None:
    path = write(tmp_path, "# nothing\nv 0 0 0\n")
    with pytest.raises(uc.ObjError, match="no faces") as e:
        uc.read_obj(path)
    assert e.value.line is None


def test_a_missing_file_is_an_os_error(tmp_path: Path) -> None:
    with pytest.raises(FileNotFoundError):
        uc.read_obj(tmp_path / "absent.obj")


def test_the_arrays_are_what_set_mesh_and_step_take(tmp_path: Path, daemon) -> None:
    m = uc.read_obj(write(tmp_path, QUAD_AND_PENTAGON))
    with uc.Client(session=daemon.session, timeout=5.0) as c:
        c.set_mesh(m.triangles, m.uv, uv_indices=m.uv_indices, vertex_count=m.vertex_count, mass=0.01, dt=0.01)
        r = c.step(m.positions, frame=0)
        assert r.status == "ok", r.reason
        assert r.forces.shape == (m.vertex_count, 3)
        assert r.report["units"] == "physical"
        assert r.report["intersecting_pairs"] == 0
