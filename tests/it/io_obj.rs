//! OBJ reading and writing: what loads, what is refused (and how it is said), round trips.

use crate::common;

use common::{fixture, BAD_INPUTS};
use proptest::prelude::*;
use untangle::io::{read_mesh, read_obj, write_obj, Location};
use untangle::mesh::{Mesh, MeshError};

#[test]
fn quad_loads_with_its_uvs() {
    let m = read_mesh(fixture("quad.obj")).unwrap();
    assert_eq!(m.positions.len(), 4);
    assert_eq!(m.uvs.len(), 4);
    assert_eq!(m.triangles, vec![[0, 1, 2], [0, 2, 3]]);
    assert_eq!(m.tri_uvs, vec![[0, 1, 2], [0, 2, 3]]);
    assert_eq!(m.positions[2], [1.0, 1.0, 0.0]);
}

#[test]
fn uv_seam_keeps_per_corner_uvs() {
    let m = read_mesh(fixture("seam.obj")).unwrap();
    assert_eq!(m.triangles, vec![[0, 1, 2], [1, 3, 2]]);
    assert_eq!(m.tri_uvs, vec![[0, 1, 2], [3, 4, 5]]);
    // Vertex 1 (the shared edge's end) has a different uv in each face.
    assert_eq!(m.triangle_uvs(0)[1], [0.5, 0.0]);
    assert_eq!(m.triangle_uvs(1)[0], [0.6, 0.1]);
    // Across the seam the cloth is still one piece.
    let topo = untangle::mesh::Topology::build(&m).unwrap();
    assert_eq!(topo.component_count, 1);
}

#[test]
fn polygons_fan_and_relative_indices_resolve() {
    let m = read_mesh(fixture("polygon.obj")).unwrap();
    assert_eq!(m.positions.len(), 7);
    // The quad becomes 2 triangles, the pentagon 3, all fanned from the first corner.
    assert_eq!(
        m.triangles,
        vec![[0, 1, 2], [0, 2, 3], [1, 4, 5], [1, 5, 6], [1, 6, 2]]
    );
    assert_eq!(
        m.tri_uvs,
        vec![[0, 1, 2], [0, 2, 3], [1, 4, 5], [1, 5, 6], [1, 6, 2]]
    );
}

#[test]
fn every_bad_input_is_refused_with_file_place_and_problem() {
    for case in BAD_INPUTS {
        let err = read_mesh(fixture(case.file))
            .err()
            .unwrap_or_else(|| panic!("{} loaded", case.file));
        case.check(&err.to_string());
    }
}

#[test]
fn mesh_level_problems_keep_their_mesh_error() {
    let kind = |f: &str| read_mesh(fixture(f)).unwrap_err().mesh_error().cloned();
    assert!(matches!(
        kind("missing_uvs.obj"),
        Some(MeshError::MissingUvs { triangle: 1 })
    ));
    assert!(matches!(
        kind("zero_area.obj"),
        Some(MeshError::ZeroArea { triangle: 1, .. })
    ));
    assert!(matches!(
        kind("nan.obj"),
        Some(MeshError::NonFinite { index: 2, .. })
    ));
    assert!(matches!(
        kind("inf.obj"),
        Some(MeshError::NonFinite { index: 1, .. })
    ));
    assert!(matches!(kind("empty.obj"), Some(MeshError::Empty)));
}

#[test]
fn syntax_errors_name_their_line() {
    let bad = |text: &str| read_obj(text.as_bytes(), "t.obj").unwrap_err();
    let tri = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\n";
    let e = bad(&format!("{tri}f 1/1 2/2\n"));
    assert_eq!(e.location(), Some(&Location::Lines(vec![7])));
    assert!(e.to_string().contains("face has 2 corners"), "{e}");
    let e = bad(&format!("{tri}f 1/1 2/2 -4/3\n"));
    assert!(
        e.to_string()
            .contains("t.obj line 7: face refers to vertex -4 (relative) but only 3"),
        "{e}"
    );
    let e = bad(&format!("{tri}f 1/1 2/2 3/3/x\n"));
    assert!(e.to_string().contains("line 7: normal index `x`"), "{e}");
    let e = bad(&format!("{tri}f 1/1 2/2 99999999999999999999/3\n"));
    assert!(e.to_string().contains("line 7: vertex index"), "{e}");
    let e = bad(&format!("{tri}f 1/1 2 3/3\n"));
    assert_eq!(e.mesh_error(), Some(&MeshError::MissingUvs { triangle: 0 }));
    assert!(
        e.to_string().starts_with("t.obj line 7: missing uvs"),
        "{e}"
    );
    let e = bad("v 1 2\n");
    assert!(
        e.to_string()
            .contains("t.obj line 1: `v` needs 3 coordinates"),
        "{e}"
    );
    let e = bad(&format!("{tri}f 1/1 2/2 4000000000/3\n"));
    assert!(
        e.to_string()
            .contains("face refers to vertex 4000000000 but only 3 vertices"),
        "{e}"
    );
}

#[test]
fn continuation_lines_and_crlf_are_read() {
    let text =
        "v 0 0 0\r\nv 1 0 0\r\nv 0 1 0\r\nvt 0 0\r\nvt 1 0\r\nvt 0 1\r\nf 1/1 \\\r\n 2/2 3/3\r\n";
    let m = read_obj(text.as_bytes(), "t.obj").unwrap();
    assert_eq!(m.triangles, vec![[0, 1, 2]]);
    // A continued line is reported at its first line.
    let text = "v 0 0 \\\n x\n";
    let e = read_obj(text.as_bytes(), "t.obj").unwrap_err();
    assert_eq!(e.location(), Some(&Location::Lines(vec![1])));
}

/// Bytes that are not UTF-8 (a Latin-1 material name or comment) do not stop a file from
/// loading; in a statement that matters they are an error on their line. The last line needs no
/// line end.
#[test]
fn bytes_that_are_not_utf8_are_read_where_they_carry_nothing() {
    let mut text = b"# caf\xe9\nmtllib m.mtl\nusemtl caf\xe9\nv 0 0 0\nv 1 0 0\nv 0 1 0\n".to_vec();
    text.extend_from_slice(b"vt 0 0\nvt 1 0\nvt 0 1 # \xff\nf 1/1 2/2 3/3");
    let m = read_obj(&text[..], "t.obj").unwrap();
    assert_eq!(m.triangles, vec![[0, 1, 2]]);
    let bad = b"v 0 0 0\nv 1 0 \xe90\n";
    let e = read_obj(&bad[..], "t.obj").unwrap_err();
    assert_eq!(e.location(), Some(&Location::Lines(vec![2])), "{e}");
}

fn assert_bit_identical(a: &Mesh, b: &Mesh) {
    let bits3 = |v: &[[f64; 3]]| v.iter().flatten().map(|x| x.to_bits()).collect::<Vec<_>>();
    let bits2 = |v: &[[f64; 2]]| v.iter().flatten().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits3(&a.positions), bits3(&b.positions));
    assert_eq!(bits2(&a.uvs), bits2(&b.uvs));
    assert_eq!(a.triangles, b.triangles);
    assert_eq!(a.tri_uvs, b.tri_uvs);
}

fn round_trip(m: &Mesh) -> Mesh {
    let mut buf = Vec::new();
    write_obj(m, &mut buf).unwrap();
    read_obj(&buf[..], "round-trip.obj").unwrap()
}

#[test]
fn write_then_read_is_bit_exact_on_awkward_numbers() {
    let mut m = read_mesh(fixture("seam.obj")).unwrap();
    m.positions = vec![
        [0.1, -0.0, 1.0 / 3.0],
        [1e300, 5e-324, f64::MIN_POSITIVE],
        [
            -123456789.12345679,
            f64::MAX,
            f64::from_bits(0x000f_ffff_ffff_ffff),
        ],
        [std::f64::consts::PI, -1e-7, 0.3],
    ];
    m.uvs[0] = [f64::EPSILON, -0.0];
    m.uvs[5] = [1.0 - f64::EPSILON, 7e22];
    let back = round_trip(&m);
    assert_bit_identical(&m, &back);
}

/// Two triangles sharing an edge, with the given coordinates (a valid mesh for almost all).
fn strip(p: [[f64; 3]; 4], uv: [[f64; 2]; 6]) -> Mesh {
    Mesh {
        positions: p.to_vec(),
        uvs: uv.to_vec(),
        triangles: vec![[0, 1, 2], [1, 3, 2]],
        tri_uvs: vec![[0, 1, 2], [3, 4, 5]],
    }
}

fn finite() -> impl Strategy<Value = f64> {
    any::<u64>()
        .prop_map(f64::from_bits)
        .prop_filter("finite", |x| x.is_finite())
}

proptest! {
    #[test]
    fn write_then_read_is_bit_exact(
        p in prop::array::uniform4(prop::array::uniform3(finite())),
        uv in prop::array::uniform6(prop::array::uniform2(finite())),
    ) {
        let m = strip(p, uv);
        prop_assume!(untangle::mesh::validate(&m).is_ok());
        let back = round_trip(&m);
        assert_bit_identical(&m, &back);
    }

    #[test]
    fn no_input_makes_the_reader_panic(text in "[vtfn0-9/ .#\\\\\\-e\n]{0,300}") {
        let _ = read_obj(text.as_bytes(), "fuzz.obj");
    }

    #[test]
    fn no_bytes_make_the_reader_panic(bytes in prop::collection::vec(any::<u8>(), 0..300)) {
        let _ = read_obj(&bytes[..], "fuzz.obj");
    }
}

#[test]
fn errors_count_faces_and_vertices_from_one_as_the_file_does() {
    // Face 2 is a quad; its second triangle repeats vertex 3.
    let text = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n\
                f 1/1 2/2 3/3\nf 1/1 3/3 3/3 4/4\n";
    let e = read_obj(text.as_bytes(), "q.obj").unwrap_err();
    let msg = e.to_string();
    assert!(
        msg.starts_with("q.obj line 10: a triangle of face 2 (vertices 1, 3 and 3) has zero area"),
        "{msg}"
    );
    // The 0-based mesh error is still there for programs.
    assert!(matches!(
        e.mesh_error(),
        Some(MeshError::ZeroArea {
            triangle: 1,
            vertices: [0, 2, 2]
        })
    ));
}
