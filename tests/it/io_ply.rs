//! PLY reading: ASCII and binary, the uv property names, per-corner texcoords, bad input.

use crate::common;

use common::fixture;
use proptest::prelude::*;
use untangle::io::{read_mesh, read_ply, Location};

#[test]
fn ascii_quad_with_st_uvs_is_fanned() {
    let m = read_mesh(fixture("quad_ascii.ply")).unwrap();
    assert_eq!(m.positions.len(), 4);
    assert_eq!(m.triangles, vec![[0, 1, 2], [0, 2, 3]]);
    // Per-vertex uvs: each corner takes its vertex's uv.
    assert_eq!(m.tri_uvs, m.triangles);
    assert_eq!(m.uvs[2], [1.0, 1.0]);
}

#[test]
fn texcoord_lists_give_per_corner_uvs() {
    let m = read_mesh(fixture("seam_texcoord.ply")).unwrap();
    assert_eq!(m.triangles, vec![[0, 1, 2], [1, 3, 2]]);
    assert_eq!(m.tri_uvs, vec![[0, 1, 2], [3, 4, 5]]);
    assert_eq!(m.triangle_uvs(0)[1], [0.5, 0.0]);
    // ASCII numbers keep the precision they are written with, whatever the declared type.
    assert_eq!(m.triangle_uvs(1)[0], [0.6, 0.1]);
}

/// A binary PLY of `positions` with per-vertex uvs named `un`/`vn`, an extra per-vertex property
/// and an extra element before the faces (both must be read past), faces with a uchar count.
fn binary_ply(
    little: bool,
    names: (&str, &str),
    positions: &[[f64; 3]],
    uvs: &[[f64; 2]],
    faces: &[&[i32]],
) -> Vec<u8> {
    let fmt = if little {
        "binary_little_endian"
    } else {
        "binary_big_endian"
    };
    let mut out = format!(
        "ply\nformat {fmt} 1.0\ncomment made by a test\nelement vertex {}\nproperty double x\nproperty double y\nproperty double z\nproperty uchar flags\nproperty float {}\nproperty float {}\nelement edge 1\nproperty int vertex1\nproperty int vertex2\nelement face {}\nproperty uchar quality\nproperty list uchar int vertex_indices\nend_header\n",
        positions.len(),
        names.0,
        names.1,
        faces.len()
    )
    .into_bytes();
    macro_rules! put {
        ($x:expr) => {
            if little {
                out.extend_from_slice(&$x.to_le_bytes())
            } else {
                out.extend_from_slice(&$x.to_be_bytes())
            }
        };
    }
    for (p, uv) in positions.iter().zip(uvs) {
        for &c in p {
            put!(c);
        }
        put!(7u8);
        put!(uv[0] as f32);
        put!(uv[1] as f32);
    }
    put!(0i32);
    put!(1i32);
    for f in faces {
        put!(9u8);
        put!(f.len() as u8);
        for &i in *f {
            put!(i);
        }
    }
    out
}

const SQUARE: [[f64; 3]; 5] = [
    [0.0, 0.0, 0.0],
    [1.0, 0.0, 0.0],
    [1.0, 1.0, 0.0],
    [0.0, 1.0, 0.0],
    [0.5, 0.5, 1.0 / 3.0],
];
const SQUARE_UV: [[f64; 2]; 5] = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0], [0.5, 0.5]];

#[test]
fn binary_little_and_big_endian_read_the_same_mesh() {
    for little in [true, false] {
        for names in [("u", "v"), ("s", "t"), ("texture_u", "texture_v")] {
            let data = binary_ply(
                little,
                names,
                &SQUARE,
                &SQUARE_UV,
                &[&[0, 1, 4], &[1, 2, 3, 4]],
            );
            let m = read_ply(&data, "b.ply").unwrap_or_else(|e| panic!("{names:?}: {e}"));
            assert_eq!(m.positions, SQUARE.to_vec());
            assert_eq!(m.uvs, SQUARE_UV.to_vec());
            assert_eq!(m.triangles, vec![[0, 1, 4], [1, 2, 3], [1, 3, 4]]);
            assert_eq!(m.tri_uvs, m.triangles);
        }
    }
}

#[test]
fn binary_errors_name_the_element() {
    let data = binary_ply(
        true,
        ("u", "v"),
        &SQUARE,
        &SQUARE_UV,
        &[&[0, 1, 4], &[1, 2, 9]],
    );
    let e = read_ply(&data, "b.ply").unwrap_err();
    assert_eq!(
        e.location(),
        Some(&Location::Elements {
            element: "face".into(),
            indices: vec![1]
        })
    );
    assert!(
        e.to_string()
            .starts_with("b.ply face 1: face refers to vertex 9 but only 5 vertices are defined"),
        "{e}"
    );

    let e = read_ply(&data, "b.ply").unwrap_err();
    assert!(!e.to_string().contains('\n'));

    // Negative index.
    let data = binary_ply(true, ("u", "v"), &SQUARE, &SQUARE_UV, &[&[0, -1, 4]]);
    let e = read_ply(&data, "b.ply").unwrap_err();
    assert!(
        e.to_string()
            .contains("b.ply face 0: negative vertex index"),
        "{e}"
    );

    // Truncated in the middle of the vertex data.
    let data = binary_ply(true, ("u", "v"), &SQUARE, &SQUARE_UV, &[&[0, 1, 4]]);
    let header_end = data.windows(11).position(|w| w == b"end_header\n").unwrap() + 11;
    let cut = &data[..header_end + 2 * 33 + 10];
    let e = read_ply(cut, "b.ply").unwrap_err();
    assert!(e.to_string().contains("b.ply"), "{e}");
    assert!(
        e.to_string().contains("file ends") || e.to_string().contains("declares"),
        "{e}"
    );

    // A mesh-level problem in binary: the zero-area face is named by its face index.
    let data = binary_ply(
        true,
        ("u", "v"),
        &SQUARE,
        &SQUARE_UV,
        &[&[0, 1, 4], &[0, 1, 1]],
    );
    let e = read_ply(&data, "b.ply").unwrap_err();
    assert!(e.to_string().starts_with("b.ply face 1: triangle 1"), "{e}");
    assert!(e.to_string().contains("zero area"), "{e}");
}

#[test]
fn an_untrusted_list_length_is_checked_before_reading() {
    let mut data = binary_ply(true, ("u", "v"), &SQUARE, &SQUARE_UV, &[&[0, 1, 4]]);
    // Claim 255 indices in the last face: far more than the bytes left.
    let n = data.len();
    data[n - 13] = 255;
    let e = read_ply(&data, "b.ply").unwrap_err();
    assert!(
        e.to_string()
            .contains("b.ply face 0: list of 255 values runs past the end"),
        "{e}"
    );
}

#[test]
fn ascii_errors_name_the_line() {
    let head = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nproperty float u\nproperty float v\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n";
    let e = read_ply(
        format!("{head}0 0 0 0 0\n1 0 0 1 x\n0 1 0 0 1\n3 0 1 2\n").as_bytes(),
        "a.ply",
    )
    .unwrap_err();
    assert!(
        e.to_string()
            .starts_with("a.ply line 13: `x` is not a number"),
        "{e}"
    );
    let e = read_ply(
        format!("{head}0 0 0 0 0\n1 0 0 1 0 5\n0 1 0 0 1\n3 0 1 2\n").as_bytes(),
        "a.ply",
    )
    .unwrap_err();
    assert!(
        e.to_string()
            .starts_with("a.ply line 13: more values on the line"),
        "{e}"
    );
    let e = read_ply(
        format!("{head}0 0 0 0 0\n1 0 0 1 0\n0 nan 0 0 1\n3 0 1 2\n").as_bytes(),
        "a.ply",
    )
    .unwrap_err();
    assert!(
        e.to_string()
            .starts_with("a.ply line 14: non-finite coordinate"),
        "{e}"
    );
    let e = read_ply(
        format!("{head}0 0 0 0 0\n1 0 0 1 0\n0 1 0 0 1\n2 0 1\n").as_bytes(),
        "a.ply",
    )
    .unwrap_err();
    assert!(
        e.to_string()
            .starts_with("a.ply line 15: face has 2 corners"),
        "{e}"
    );
    let e = read_ply(
        b"ply\nformat ascii 1.0\nelement vertex 3\nend_header\n",
        "a.ply",
    )
    .unwrap_err();
    assert!(e.to_string().starts_with("a.ply line 3: "), "{e}");
    let e = read_ply(b"PLY\n", "a.ply").unwrap_err();
    assert!(e.to_string().contains("not a PLY file"), "{e}");
    let e = read_ply(b"ply\nformat ascii 1.0\nelement vertex 1\n", "a.ply").unwrap_err();
    assert!(e.to_string().contains("no `end_header`"), "{e}");
}

#[test]
fn every_ply_bad_input_names_file_place_and_problem() {
    for case in common::BAD_INPUTS
        .iter()
        .filter(|c| c.file.ends_with(".ply"))
    {
        let e = read_mesh(fixture(case.file)).unwrap_err();
        case.check(&e.to_string());
    }
}

proptest! {
    #[test]
    fn no_bytes_make_the_reader_panic(bytes in prop::collection::vec(any::<u8>(), 0..400)) {
        let _ = read_ply(&bytes, "fuzz.ply");
    }

    #[test]
    fn no_body_after_a_valid_header_makes_the_reader_panic(
        little in any::<bool>(),
        body in prop::collection::vec(any::<u8>(), 0..400),
    ) {
        let data = binary_ply(little, ("u", "v"), &SQUARE, &SQUARE_UV, &[&[0, 1, 4]]);
        let end = data.windows(11).position(|w| w == b"end_header\n").unwrap() + 11;
        let mut d = data[..end].to_vec();
        d.extend_from_slice(&body);
        let _ = read_ply(&d, "fuzz.ply");
    }

    #[test]
    fn no_ascii_body_makes_the_reader_panic(body in "[0-9 .\\-\nnaie]{0,200}") {
        let head = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nproperty float u\nproperty float v\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n";
        let _ = read_ply(format!("{head}{body}").as_bytes(), "fuzz.ply");
    }

    #[test]
    fn a_flipped_byte_never_panics(at in 0usize..400, byte in any::<u8>()) {
        let mut data = binary_ply(true, ("u", "v"), &SQUARE, &SQUARE_UV, &[&[0, 1, 4], &[1, 2, 3, 4]]);
        let i = at % data.len();
        data[i] = byte;
        let _ = read_ply(&data, "fuzz.ply");
    }
}

#[test]
fn a_non_finite_texcoord_is_named_by_its_face() {
    let head = "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nproperty list uchar float texcoord\nend_header\n";
    let mut d = head.as_bytes().to_vec();
    for p in [[0f32, 0., 0.], [1., 0., 0.], [0., 1., 0.]] {
        for c in p {
            d.extend_from_slice(&c.to_le_bytes());
        }
    }
    d.push(3);
    for i in [0i32, 1, 2] {
        d.extend_from_slice(&i.to_le_bytes());
    }
    d.push(6);
    for t in [0f32, 0., 1., 0., f32::INFINITY, 1.] {
        d.extend_from_slice(&t.to_le_bytes());
    }
    let e = read_ply(&d, "t.ply").unwrap_err();
    assert!(
        e.to_string()
            .starts_with("t.ply face 0: non-finite coordinate in uv 2: inf"),
        "{e}"
    );
    // Without the infinity it loads, with per-corner uvs.
    let n = d.len();
    d[n - 8..n - 4].copy_from_slice(&0.5f32.to_le_bytes());
    let m = read_ply(&d, "t.ply").unwrap();
    assert_eq!(m.uvs, vec![[0.0, 0.0], [1.0, 0.0], [0.5, 1.0]]);
}
