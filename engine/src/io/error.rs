//! What can go wrong reading a mesh file, always said with the file and the place in it.

use crate::mesh::MeshError;
use std::fmt;

/// Where in a mesh file a problem is.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Location {
    /// Nowhere in particular (the whole file).
    File,
    /// 1-based line numbers (OBJ, ASCII PLY), ascending, at least one.
    Lines(Vec<usize>),
    /// 0-based element indices of a binary PLY (`element` is `vertex` or `face`).
    Elements {
        element: String,
        indices: Vec<usize>,
    },
}

impl fmt::Display for Location {
    /// Formats as a suffix of the file name: `""`, `" line 12"`, `" lines 3, 4 and 9"`,
    /// `" face 7"`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fn list(f: &mut fmt::Formatter<'_>, one: &str, many: &str, xs: &[usize]) -> fmt::Result {
            match xs {
                [] => Ok(()),
                [x] => write!(f, " {one} {x}"),
                [init @ .., last] => {
                    write!(f, " {many} ")?;
                    for (i, x) in init.iter().enumerate() {
                        if i > 0 {
                            write!(f, ", ")?;
                        }
                        write!(f, "{x}")?;
                    }
                    write!(f, " and {last}")
                }
            }
        }
        match self {
            Location::File => Ok(()),
            Location::Lines(l) => list(f, "line", "lines", l),
            Location::Elements { element, indices } => {
                let many = format!("{element}s");
                list(f, element, &many, indices)
            }
        }
    }
}

/// Why a mesh file could not be read. Every message is one line that names the file, the place
/// (line number, or element index in a binary PLY) and the problem.
#[derive(Debug, thiserror::Error)]
pub enum ReadError {
    /// The file could not be opened or read.
    #[error("{file}: cannot read: {source}")]
    Io {
        file: String,
        #[source]
        source: std::io::Error,
    },
    /// The file name does not say which format it is.
    #[error("{file}: unknown mesh format: expected a file ending in .obj or .ply")]
    UnknownFormat { file: String },
    /// The file's text (or binary layout) does not follow the format.
    #[error("{file}{at}: {message}")]
    Syntax {
        file: String,
        at: Location,
        message: String,
    },
    /// The file parsed, but the mesh it describes cannot be analysed.
    #[error("{file}{at}: {source}")]
    Mesh {
        file: String,
        at: Location,
        #[source]
        source: MeshError,
    },
    /// As [`ReadError::Mesh`], said in the file's own numbering: an OBJ counts vertices, uvs and
    /// faces from 1, and a face with more than three corners is one face (`source` keeps the
    /// 0-based indices of the triangulated mesh).
    #[error("{file}{at}: {message}")]
    MeshInFile {
        file: String,
        at: Location,
        #[source]
        source: Box<MeshError>,
        message: Box<str>,
    },
}

impl ReadError {
    /// The mesh-level problem, if the file parsed but the mesh is unusable.
    pub fn mesh_error(&self) -> Option<&MeshError> {
        match self {
            ReadError::Mesh { source, .. } => Some(source),
            ReadError::MeshInFile { source, .. } => Some(source),
            _ => None,
        }
    }

    /// The place in the file, if the error has one.
    pub fn location(&self) -> Option<&Location> {
        match self {
            ReadError::Syntax { at, .. }
            | ReadError::Mesh { at, .. }
            | ReadError::MeshInFile { at, .. } => Some(at),
            _ => None,
        }
    }
}

/// Where each vertex, uv and triangle of a parsed mesh came from, so that mesh-level errors
/// (which use 0-based indices) can be reported at their place in the file.
#[derive(Clone, Debug)]
pub(crate) struct SourceMap {
    /// `true`: the numbers below are 1-based lines; `false`: 0-based element indices.
    pub lines: bool,
    pub vertex: Vec<u32>,
    pub uv: Vec<u32>,
    /// What a binary file's `uv` numbers index: `vertex`, or `face` for per-corner texcoords.
    pub uv_element: &'static str,
    pub triangle: Vec<u32>,
    /// `Some` for a format that counts from 1 (OBJ): the 0-based input face of each triangle.
    pub face: Option<Vec<u32>>,
}

impl Default for SourceMap {
    fn default() -> Self {
        SourceMap {
            lines: true,
            vertex: Vec::new(),
            uv: Vec::new(),
            uv_element: "vertex",
            triangle: Vec::new(),
            face: None,
        }
    }
}

impl SourceMap {
    fn at(&self, element: &'static str, table: &[u32], idx: &[usize]) -> Location {
        let mut v: Vec<usize> = idx
            .iter()
            .filter_map(|&i| table.get(i).map(|&x| x as usize))
            .collect();
        v.sort_unstable();
        v.dedup();
        if v.is_empty() {
            Location::File
        } else if self.lines {
            Location::Lines(v)
        } else {
            Location::Elements {
                element: element.to_string(),
                indices: v,
            }
        }
    }

    /// The mesh error in the file's numbering, for a format that counts from 1 (see
    /// [`SourceMap::face`]); `None` for one that counts from 0.
    pub fn in_file_terms(&self, e: &MeshError) -> Option<String> {
        let faces = self.face.as_ref()?;
        let face = |t: usize| {
            let f = faces.get(t).map_or(t as u64, |&f| f as u64) + 1;
            let split = faces.iter().filter(|&&x| Some(&x) == faces.get(t)).count() > 1;
            if split {
                format!("a triangle of face {f}")
            } else {
                format!("face {f}")
            }
        };
        Some(match e {
            MeshError::VertexIndexOutOfRange {
                triangle,
                index,
                count,
            } => format!(
                "{} refers to vertex {}, but the file has {count} vertices",
                face(*triangle),
                index + 1
            ),
            MeshError::UvIndexOutOfRange {
                triangle,
                index,
                count,
            } => format!(
                "{} refers to texture coordinate {}, but the file has {count}",
                face(*triangle),
                index + 1
            ),
            MeshError::MissingUvs { triangle } => format!(
                "missing uvs: {} has no texture coordinates (write faces as `f v/vt`; the analysis needs the cloth's 2D parameterization)",
                face(*triangle)
            ),
            MeshError::NonFinite { what, index, value } => {
                let what = if *what == "uv" { "texture coordinate" } else { what };
                format!("non-finite coordinate in {what} {}: {value}", index + 1)
            }
            MeshError::ZeroArea { triangle, vertices } => format!(
                "{} (vertices {}, {} and {}) has zero area: its corners are collinear or repeated; remove it or move a corner",
                face(*triangle),
                vertices[0] as u64 + 1,
                vertices[1] as u64 + 1,
                vertices[2] as u64 + 1
            ),
            MeshError::Empty => {
                "empty mesh: no triangles to analyse (an OBJ needs `f` lines, a PLY a face element)"
                    .to_string()
            }
            other => other.to_string(),
        })
    }

    /// The place of the element a mesh error names.
    pub fn locate(&self, e: &MeshError) -> Location {
        match e {
            MeshError::Empty
            | MeshError::UvTriangleMismatch { .. }
            | MeshError::PositionCountMismatch { .. }
            | MeshError::TooLarge { .. } => Location::File,
            MeshError::VertexIndexOutOfRange { triangle, .. }
            | MeshError::UvIndexOutOfRange { triangle, .. }
            | MeshError::MissingUvs { triangle }
            | MeshError::ZeroArea { triangle, .. } => self.at("face", &self.triangle, &[*triangle]),
            MeshError::NonFinite { what, index, .. } => {
                if *what == "uv" {
                    self.at(self.uv_element, &self.uv, &[*index])
                } else {
                    self.at("vertex", &self.vertex, &[*index])
                }
            }
        }
    }
}
