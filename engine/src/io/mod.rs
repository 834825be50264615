//! Mesh files in and out, and the analysis report.
//!
//! - [`read_mesh`] / [`load_mesh`]: an OBJ or PLY file (by extension) to a validated [`Mesh`];
//!   every problem is a [`ReadError`] naming the file, the line (or binary element) and what is
//!   wrong, including the mesh-level problems of [`crate::mesh::validate`] and
//!   [`Topology::build`] (missing uvs, indices out of range, zero-area triangles, non-finite
//!   coordinates, an empty mesh). Edges with three or more triangles are read: the analysis
//!   cuts the mesh open along them (see [`crate::mesh::sheets`]).
//! - [`write_obj`]: a mesh to OBJ, bit-exact on reading back.
//! - [`rewrite_obj`]: new positions into an OBJ as it was given (its faces, materials, groups).
//! - [`Report`] and [`text_summary`]: an [`crate::gia::Analysis`] as the JSON report of
//!   `untangle analyze --json`, or as a readable summary.

mod error;
mod obj;
mod obj_rewrite;
mod ply;
mod report;

pub use error::{Location, ReadError};
pub use obj::write_obj;
pub use obj_rewrite::rewrite_obj;
pub use report::{text_summary, KindCounts, PathReport, Report, TimingsReport};

use crate::mesh::{validate, Mesh, Topology};
use error::SourceMap;
use std::io::{BufRead, Read};
use std::path::Path;

/// The mesh formats [`read_mesh`] knows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MeshFormat {
    Obj,
    Ply,
}

impl MeshFormat {
    /// The format a file name's extension says (case-insensitive), if any.
    pub fn from_path(path: &Path) -> Option<MeshFormat> {
        let ext = path.extension()?.to_str()?.to_ascii_lowercase();
        match ext.as_str() {
            "obj" => Some(MeshFormat::Obj),
            "ply" => Some(MeshFormat::Ply),
            _ => None,
        }
    }
}

/// Reads and validates an OBJ or PLY file (chosen by its extension).
pub fn read_mesh(path: impl AsRef<Path>) -> Result<Mesh, ReadError> {
    load_mesh(path).map(|(mesh, _)| mesh)
}

/// Like [`read_mesh`], also returning the topology built while validating (so callers such as
/// [`crate::gia::analyze_with_topology`] need not build it again).
pub fn load_mesh(path: impl AsRef<Path>) -> Result<(Mesh, Topology), ReadError> {
    load_mesh_faces(path).map(|(m, t, _)| (m, t))
}

/// Like [`load_mesh`], also returning, for an OBJ, the 0-based input face of each triangle (a
/// quad or n-gon is split into several triangles of one face); `None` for a PLY.
pub fn load_mesh_faces(
    path: impl AsRef<Path>,
) -> Result<(Mesh, Topology, Option<Vec<u32>>), ReadError> {
    let path = path.as_ref();
    let file = path.display().to_string();
    let format = MeshFormat::from_path(path)
        .ok_or_else(|| ReadError::UnknownFormat { file: file.clone() })?;
    let io = |source| ReadError::Io {
        file: file.clone(),
        source,
    };
    let f = std::fs::File::open(path).map_err(io)?;
    let (mesh, mut map) = match format {
        MeshFormat::Obj => obj::parse_obj(std::io::BufReader::new(f), &file)?,
        MeshFormat::Ply => {
            let mut data = Vec::new();
            std::io::BufReader::new(f)
                .read_to_end(&mut data)
                .map_err(io)?;
            ply::parse_ply(&data, &file)?
        }
    };
    let (mesh, topo) = check(mesh, &map, &file)?;
    Ok((mesh, topo, map.face.take()))
}

/// Reads and validates OBJ text; `file` is the name used in error messages.
pub fn read_obj(reader: impl BufRead, file: &str) -> Result<Mesh, ReadError> {
    let (mesh, map) = obj::parse_obj(reader, file)?;
    check(mesh, &map, file).map(|(m, _)| m)
}

/// Reads and validates PLY bytes; `file` is the name used in error messages.
pub fn read_ply(data: &[u8], file: &str) -> Result<Mesh, ReadError> {
    let (mesh, map) = ply::parse_ply(data, file)?;
    check(mesh, &map, file).map(|(m, _)| m)
}

/// Validation and topology, with errors placed at their line or element.
fn check(mesh: Mesh, map: &SourceMap, file: &str) -> Result<(Mesh, Topology), ReadError> {
    let located = |source| match map.in_file_terms(&source) {
        Some(message) => ReadError::MeshInFile {
            file: file.to_string(),
            at: map.locate(&source),
            source: Box::new(source),
            message: message.into(),
        },
        None => ReadError::Mesh {
            file: file.to_string(),
            at: map.locate(&source),
            source,
        },
    };
    validate(&mesh).map_err(located)?;
    let topo = Topology::build(&mesh).map_err(located)?;
    Ok((mesh, topo))
}
