//! Shared test helpers: fixture paths and the table of bad inputs with the error each must give.
#![allow(dead_code)]

use std::path::PathBuf;

pub mod ipc;

/// Path of a file under `tests/fixtures/`.
pub fn fixture(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests")
        .join("fixtures")
        .join(name)
}

/// A bad input file and what its error must say.
pub struct BadInput {
    /// File under `tests/fixtures/`.
    pub file: &'static str,
    /// The place the message must name, as it is printed (e.g. `line 9`), if any.
    pub at: Option<&'static str>,
    /// Text the message must contain: the problem.
    pub problem: &'static str,
}

/// Every bad input a mesh file can carry that the readers must refuse by name.
pub const BAD_INPUTS: &[BadInput] = &[
    BadInput {
        file: "missing_uvs.obj",
        at: Some("line 9"),
        problem: "missing uvs: face 2 has no texture coordinates",
    },
    BadInput {
        file: "index_out_of_range.obj",
        at: Some("line 8"),
        problem: "face refers to vertex 4 but only 3 vertices are defined",
    },
    BadInput {
        file: "uv_out_of_range.obj",
        at: Some("line 6"),
        problem: "face refers to texture coordinate 3 but only 2 are defined",
    },
    BadInput {
        file: "zero_index.obj",
        at: Some("line 7"),
        problem: "index 0 is invalid",
    },
    BadInput {
        file: "zero_area.obj",
        at: Some("line 10"),
        problem: "face 2 (vertices 1, 2 and 4) has zero area",
    },
    BadInput {
        file: "nan.obj",
        at: Some("line 3"),
        problem: "non-finite coordinate in vertex 3",
    },
    BadInput {
        file: "inf.obj",
        at: Some("line 2"),
        problem: "non-finite coordinate",
    },
    BadInput {
        file: "empty.obj",
        at: None,
        problem: "empty mesh",
    },
    BadInput {
        file: "bad_number.obj",
        at: Some("line 2"),
        problem: "`0,5` is not a number",
    },
    BadInput {
        file: "missing_uvs.ply",
        at: Some("line 3"),
        problem: "missing uvs",
    },
    BadInput {
        file: "index_out_of_range.ply",
        at: Some("line 15"),
        problem: "face refers to vertex 3 but only 3 vertices are defined",
    },
    BadInput {
        file: "huge_count.ply",
        at: Some("line 3"),
        problem: "header declares 4000000000000 `vertex` elements",
    },
];

impl BadInput {
    /// Checks a one-line message: names the file, the place and the problem.
    pub fn check(&self, message: &str) {
        assert!(
            !message.contains('\n'),
            "{}: not one line: {message:?}",
            self.file
        );
        assert!(
            message.contains(self.file),
            "{}: file not named: {message}",
            self.file
        );
        if let Some(at) = self.at {
            assert!(
                message.contains(&format!("{} {at}: ", self.file)),
                "{}: place `{at}` not named: {message}",
                self.file
            );
        } else {
            assert!(
                message.contains(&format!("{}: ", self.file)),
                "{}: {message}",
                self.file
            );
        }
        assert!(
            message.contains(self.problem),
            "{}: problem `{}` not named: {message}",
            self.file,
            self.problem
        );
    }
}

/// `a` without its timings (two analyses of the same positions are then equal).
pub fn without_timings(a: &untangle::gia::Analysis) -> untangle::gia::Analysis {
    let mut a = a.clone();
    a.timings = Default::default();
    a
}

/// The vertices within `edges` mean edge lengths (in x, y) of the middle vertex of `m`.
pub fn patch_around_middle(m: &untangle::mesh::Mesh, edges: f64) -> Vec<usize> {
    let r = edges * m.mean_edge_length();
    let c = m.positions[m.vertex_count() / 2];
    (0..m.vertex_count())
        .filter(|&i| {
            let p = m.positions[i];
            (p[0] - c[0]).powi(2) + (p[1] - c[1]).powi(2) < r * r
        })
        .collect()
}
