//! Stanford PLY reading: `ascii`, `binary_little_endian` and `binary_big_endian`.
//!
//! Vertices need `x`, `y`, `z` and a uv pair named `u v`, `s t`, `texture_u texture_v` or
//! `texture_s texture_t` (any numeric types). Faces need a list named `vertex_indices` or
//! `vertex_index`; polygons are split into a fan from their first corner. A per-vertex uv becomes
//! the uv of every corner at that vertex. A face list `texcoord` (MeshLab's per-corner uvs, two
//! numbers per corner) takes precedence when present, so uv seams survive. Other elements and
//! properties are read past and ignored.
//!
//! An element count in the header is untrusted: it is checked against the bytes that actually
//! follow before anything is reserved for it.

use super::error::{Location, ReadError, SourceMap};
use crate::mesh::{Mesh, MeshError};

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Format {
    Ascii,
    BinaryLe,
    BinaryBe,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Scalar {
    fn parse(s: &str) -> Option<Scalar> {
        Some(match s {
            "char" | "int8" => Scalar::I8,
            "uchar" | "uint8" => Scalar::U8,
            "short" | "int16" => Scalar::I16,
            "ushort" | "uint16" => Scalar::U16,
            "int" | "int32" => Scalar::I32,
            "uint" | "uint32" => Scalar::U32,
            "float" | "float32" => Scalar::F32,
            "double" | "float64" => Scalar::F64,
            _ => return None,
        })
    }
    fn size(self) -> usize {
        match self {
            Scalar::I8 | Scalar::U8 => 1,
            Scalar::I16 | Scalar::U16 => 2,
            Scalar::I32 | Scalar::U32 | Scalar::F32 => 4,
            Scalar::F64 => 8,
        }
    }
    fn is_integer(self) -> bool {
        !matches!(self, Scalar::F32 | Scalar::F64)
    }
}

#[derive(Clone, Debug)]
enum Property {
    Scalar {
        name: String,
        ty: Scalar,
    },
    List {
        name: String,
        count: Scalar,
        item: Scalar,
    },
}

impl Property {
    fn name(&self) -> &str {
        match self {
            Property::Scalar { name, .. } | Property::List { name, .. } => name,
        }
    }
    /// The fewest bytes (binary) or bytes of text (ASCII: a digit and a separator) it can take.
    fn min_size(&self, format: Format) -> usize {
        match (self, format) {
            (_, Format::Ascii) => 2,
            (Property::Scalar { ty, .. }, _) => ty.size(),
            (Property::List { count, .. }, _) => count.size(),
        }
    }
}

#[derive(Clone, Debug)]
struct Element {
    name: String,
    count: u64,
    props: Vec<Property>,
    /// Header line that declared the element.
    line: usize,
}

/// Parses a PLY file (its whole bytes) into a mesh and where its elements came from. The mesh is
/// not validated beyond index ranges; see [`super::read_ply`].
pub(crate) fn parse_ply(data: &[u8], file: &str) -> Result<(Mesh, SourceMap), ReadError> {
    let err = |at: Location, message: String| ReadError::Syntax {
        file: file.to_string(),
        at,
        message,
    };
    let line_err = |line: usize, message: String| err(Location::Lines(vec![line]), message);

    // ---- header ----
    let mut pos = 0usize;
    let mut line_no = 0usize;
    let mut next_line = |pos: &mut usize| -> Option<String> {
        if *pos >= data.len() {
            return None;
        }
        let end = data[*pos..]
            .iter()
            .position(|&b| b == b'\n')
            .map_or(data.len(), |i| *pos + i);
        let mut l = &data[*pos..end];
        if l.last() == Some(&b'\r') {
            l = &l[..l.len() - 1];
        }
        *pos = (end + 1).min(data.len());
        line_no += 1;
        Some(String::from_utf8_lossy(l).into_owned())
    };
    match next_line(&mut pos) {
        Some(l) if l.trim_end() == "ply" => {}
        _ => {
            return Err(line_err(
                1,
                "not a PLY file: the first line must be `ply`".to_string(),
            ))
        }
    }
    let mut format = None;
    let mut elements: Vec<Element> = Vec::new();
    let mut header_lines = 1usize;
    loop {
        let Some(l) = next_line(&mut pos) else {
            return Err(err(
                Location::File,
                "PLY header has no `end_header` line".to_string(),
            ));
        };
        header_lines += 1;
        let ln = header_lines;
        let mut tok = l.split_ascii_whitespace();
        match tok.next() {
            None | Some("comment") | Some("obj_info") => {}
            Some("format") => {
                format = Some(match tok.next() {
                    Some("ascii") => Format::Ascii,
                    Some("binary_little_endian") => Format::BinaryLe,
                    Some("binary_big_endian") => Format::BinaryBe,
                    other => {
                        return Err(line_err(
                            ln,
                            format!("unknown PLY format `{}` (expected ascii, binary_little_endian or binary_big_endian)", other.unwrap_or("")),
                        ))
                    }
                });
            }
            Some("element") => {
                let name = tok.next().unwrap_or("").to_string();
                let count = tok
                    .next()
                    .and_then(|c| c.parse::<u64>().ok())
                    .ok_or_else(|| {
                        line_err(
                            ln,
                            "`element` needs a name and a non-negative integer count".to_string(),
                        )
                    })?;
                elements.push(Element {
                    name,
                    count,
                    props: Vec::new(),
                    line: ln,
                });
            }
            Some("property") => {
                let Some(el) = elements.last_mut() else {
                    return Err(line_err(ln, "`property` before any `element`".to_string()));
                };
                let ty = tok.next().unwrap_or("");
                let bad_type = |t: &str| line_err(ln, format!("unknown PLY property type `{t}`"));
                let prop = if ty == "list" {
                    let c = tok.next().unwrap_or("");
                    let count = Scalar::parse(c).ok_or_else(|| bad_type(c))?;
                    if !count.is_integer() {
                        return Err(line_err(
                            ln,
                            format!("list count type `{c}` must be an integer type"),
                        ));
                    }
                    let i = tok.next().unwrap_or("");
                    let item = Scalar::parse(i).ok_or_else(|| bad_type(i))?;
                    Property::List {
                        name: tok.next().unwrap_or("").to_string(),
                        count,
                        item,
                    }
                } else {
                    Property::Scalar {
                        ty: Scalar::parse(ty).ok_or_else(|| bad_type(ty))?,
                        name: tok.next().unwrap_or("").to_string(),
                    }
                };
                el.props.push(prop);
            }
            Some("end_header") => break,
            Some(other) => {
                return Err(line_err(
                    ln,
                    format!("unknown PLY header keyword `{other}`"),
                ));
            }
        }
    }
    let Some(format) = format else {
        return Err(err(
            Location::File,
            "PLY header has no `format` line".to_string(),
        ));
    };

    // ---- the declared elements must fit in the bytes that follow ----
    let remaining = (data.len() - pos) as u64;
    let mut need: u64 = 0;
    for el in &elements {
        let min: u64 = el.props.iter().map(|p| p.min_size(format) as u64).sum();
        need = need.saturating_add(el.count.saturating_mul(min.max(1)));
        if need > remaining.saturating_add(1) {
            return Err(line_err(
                el.line,
                format!(
                    "header declares {} `{}` elements, but the file holds only {remaining} bytes of data after the header",
                    el.count, el.name
                ),
            ));
        }
    }

    // ---- the body ----
    let mut body = Body {
        data,
        pos,
        format,
        line: header_lines + 1,
    };
    let mut mesh = Mesh::default();
    let mut map = SourceMap {
        lines: format == Format::Ascii,
        ..SourceMap::default()
    };
    let mut vertex_uv_ok = false;
    let mut have_vertices = false;
    let mut corner_uvs = false;
    let mut faces: Vec<(Vec<u64>, Option<Vec<f64>>)> = Vec::new();
    let mut face_locs: Vec<u32> = Vec::new();
    let mut values: Vec<f64> = Vec::new();
    let mut list: Vec<f64> = Vec::new();

    for el in &elements {
        let here = |body: &Body, i: u64| -> Location {
            if format == Format::Ascii {
                Location::Lines(vec![body.line])
            } else {
                Location::Elements {
                    element: el.name.clone(),
                    indices: vec![i as usize],
                }
            }
        };
        match el.name.as_str() {
            "vertex" if !have_vertices => {
                have_vertices = true;
                let find = |n: &str| el.props.iter().position(|p| p.name() == n);
                let xyz = [find("x"), find("y"), find("z")];
                let [Some(ix), Some(iy), Some(iz)] = xyz else {
                    return Err(line_err(
                        el.line,
                        "vertex element needs properties x, y and z".to_string(),
                    ));
                };
                let uv = [
                    ("u", "v"),
                    ("s", "t"),
                    ("texture_u", "texture_v"),
                    ("texture_s", "texture_t"),
                ]
                .iter()
                .find_map(|(a, b)| Some((find(a)?, find(b)?)));
                vertex_uv_ok = uv.is_some();
                let cap = el.count.min(remaining) as usize;
                mesh.positions.reserve(cap);
                if uv.is_some() {
                    mesh.uvs.reserve(cap);
                }
                map.vertex.reserve(cap);
                for i in 0..el.count {
                    let line = body.line;
                    body.read_element(el, &mut values, &mut list)
                        .map_err(|m| err(here(&body, i), m))?;
                    mesh.positions.push([values[ix], values[iy], values[iz]]);
                    if let Some((iu, iv)) = uv {
                        mesh.uvs.push([values[iu], values[iv]]);
                    }
                    map.vertex.push(if format == Format::Ascii {
                        line as u32
                    } else {
                        i as u32
                    });
                }
                if format == Format::Ascii {
                    map.uv = map.vertex.clone();
                }
            }
            "face" if faces.is_empty() => {
                let find = |n: &str| el.props.iter().position(|p| p.name() == n);
                let Some(vi) = find("vertex_indices").or_else(|| find("vertex_index")) else {
                    return Err(line_err(
                        el.line,
                        "face element needs a list property vertex_indices (or vertex_index)"
                            .to_string(),
                    ));
                };
                if !matches!(el.props[vi], Property::List { .. }) {
                    return Err(line_err(
                        el.line,
                        "face property vertex_indices must be a list".to_string(),
                    ));
                }
                let tc = find("texcoord").filter(|&k| matches!(el.props[k], Property::List { .. }));
                corner_uvs = tc.is_some();
                let cap = el.count.min(remaining) as usize;
                faces.reserve(cap);
                for i in 0..el.count {
                    let line = body.line;
                    let mut idx: Vec<u64> = Vec::new();
                    let mut tcs: Vec<f64> = Vec::new();
                    body.read_face(el, vi, tc, &mut values, &mut idx, &mut tcs)
                        .map_err(|m| err(here(&body, i), m))?;
                    let loc = if format == Format::Ascii {
                        line
                    } else {
                        i as usize
                    };
                    let at = || {
                        if format == Format::Ascii {
                            Location::Lines(vec![line])
                        } else {
                            here(&body, i)
                        }
                    };
                    if idx.len() < 3 {
                        return Err(err(
                            at(),
                            format!("face has {} corners; a face needs at least 3", idx.len()),
                        ));
                    }
                    if tc.is_some() && tcs.len() != 2 * idx.len() {
                        return Err(err(
                            at(),
                            format!(
                                "face has {} corners but {} texcoord values (need two per corner)",
                                idx.len(),
                                tcs.len()
                            ),
                        ));
                    }
                    faces.push((idx, tc.map(|_| tcs)));
                    face_locs.push(loc as u32);
                }
            }
            _ => {
                for i in 0..el.count {
                    body.read_element(el, &mut values, &mut list)
                        .map_err(|m| err(here(&body, i), m))?;
                }
            }
        }
    }

    // ---- faces to triangles ----
    let nv = mesh.positions.len();
    if !corner_uvs && !vertex_uv_ok && !faces.is_empty() {
        let at = elements
            .iter()
            .find(|e| e.name == "vertex")
            .map_or(Location::File, |e| Location::Lines(vec![e.line]));
        return Err(err(
            at,
            "missing uvs: the vertex element has no u,v (or s,t or texture_u,texture_v) properties and faces have no texcoord list; the analysis needs the cloth's 2D parameterization".to_string(),
        ));
    }
    let vertex_uvs = std::mem::take(&mut mesh.uvs);
    let mut uv_lines = Vec::new();
    for (f, ((idx, tcs), &loc)) in faces.iter().zip(&face_locs).enumerate() {
        let at = || {
            if format == Format::Ascii {
                Location::Lines(vec![loc as usize])
            } else {
                Location::Elements {
                    element: "face".to_string(),
                    indices: vec![f],
                }
            }
        };
        for &v in idx {
            if v >= nv as u64 {
                return Err(err(
                    at(),
                    format!("face refers to vertex {v} but only {nv} vertices are defined (PLY indices start at 0)"),
                ));
            }
        }
        let base = mesh.uvs.len() as u64;
        if let Some(tcs) = tcs {
            for c in tcs.chunks_exact(2) {
                mesh.uvs.push([c[0], c[1]]);
                uv_lines.push(loc);
            }
        }
        for k in 1..idx.len() - 1 {
            let c = [0, k, k + 1];
            mesh.triangles.push(c.map(|j| idx[j] as u32));
            mesh.tri_uvs.push(if tcs.is_some() {
                c.map(|j| (base + j as u64) as u32)
            } else {
                c.map(|j| idx[j] as u32)
            });
            map.triangle.push(loc);
            if mesh.triangles.len() > u32::MAX as usize || mesh.uvs.len() > u32::MAX as usize {
                return Err(ReadError::Mesh {
                    file: file.to_string(),
                    at: at(),
                    source: MeshError::TooLarge {
                        what: "triangles",
                        count: mesh.triangles.len(),
                        limit: u32::MAX as usize,
                    },
                });
            }
        }
    }
    if corner_uvs {
        map.uv = uv_lines;
        map.uv_element = "face";
    } else {
        mesh.uvs = vertex_uvs;
        if format != Format::Ascii {
            map.uv = map.vertex.clone();
        }
    }
    Ok((mesh, map))
}

/// A cursor over the element data.
struct Body<'a> {
    data: &'a [u8],
    pos: usize,
    format: Format,
    /// Current line (ASCII only).
    line: usize,
}

impl Body<'_> {
    /// Next ASCII token, not crossing the end of the current element's line.
    fn token(&mut self) -> Result<&str, String> {
        let d = self.data;
        while self.pos < d.len() && matches!(d[self.pos], b' ' | b'\t' | b'\r') {
            self.pos += 1;
        }
        let s = self.pos;
        while self.pos < d.len() && !d[self.pos].is_ascii_whitespace() {
            self.pos += 1;
        }
        if s == self.pos {
            return Err(if self.pos >= d.len() {
                "file ends in the middle of an element".to_string()
            } else {
                "line ends in the middle of an element".to_string()
            });
        }
        std::str::from_utf8(&d[s..self.pos]).map_err(|_| "value is not valid text".to_string())
    }

    /// In ASCII, moves past the end of the current line (an element is one line).
    fn end_element(&mut self) -> Result<(), String> {
        if self.format != Format::Ascii {
            return Ok(());
        }
        let d = self.data;
        while self.pos < d.len() && matches!(d[self.pos], b' ' | b'\t' | b'\r') {
            self.pos += 1;
        }
        if self.pos < d.len() && d[self.pos] != b'\n' {
            return Err("more values on the line than the header declares".to_string());
        }
        // Skip the newline and any blank lines.
        while self.pos < d.len() && d[self.pos].is_ascii_whitespace() {
            if d[self.pos] == b'\n' {
                self.line += 1;
            }
            self.pos += 1;
        }
        Ok(())
    }

    fn scalar(&mut self, ty: Scalar) -> Result<f64, String> {
        if self.format == Format::Ascii {
            let t = self.token()?;
            return if ty.is_integer() {
                t.parse::<i64>()
                    .map(|x| x as f64)
                    .map_err(|_| format!("`{t}` is not an integer"))
            } else {
                t.parse::<f64>()
                    .map_err(|_| format!("`{t}` is not a number"))
            };
        }
        let n = ty.size();
        let Some(b) = self.data.get(self.pos..self.pos + n) else {
            return Err("file ends in the middle of an element".to_string());
        };
        self.pos += n;
        let le = self.format == Format::BinaryLe;
        macro_rules! get {
            ($t:ty) => {{
                let a = b.try_into().expect("slice has the type's size");
                if le {
                    <$t>::from_le_bytes(a)
                } else {
                    <$t>::from_be_bytes(a)
                }
            }};
        }
        Ok(match ty {
            Scalar::I8 => get!(i8) as f64,
            Scalar::U8 => get!(u8) as f64,
            Scalar::I16 => get!(i16) as f64,
            Scalar::U16 => get!(u16) as f64,
            Scalar::I32 => get!(i32) as f64,
            Scalar::U32 => get!(u32) as f64,
            Scalar::F32 => get!(f32) as f64,
            Scalar::F64 => get!(f64),
        })
    }

    /// A list's length, checked against the bytes left before anything is read for it.
    fn list_len(&mut self, count: Scalar, item: Scalar) -> Result<usize, String> {
        let n = self.scalar(count)?;
        if n < 0.0 {
            return Err(format!("negative list length {n}"));
        }
        let left = (self.data.len() - self.pos) as f64;
        let min = if self.format == Format::Ascii {
            1.0
        } else {
            item.size() as f64
        };
        if n * min > left {
            return Err(format!("list of {n} values runs past the end of the file"));
        }
        Ok(n as usize)
    }

    /// Reads one element's scalar properties into `values` (lists are read past into `list`).
    fn read_element(
        &mut self,
        el: &Element,
        values: &mut Vec<f64>,
        list: &mut Vec<f64>,
    ) -> Result<(), String> {
        values.clear();
        for p in &el.props {
            match *p {
                Property::Scalar { ty, .. } => {
                    let x = self.scalar(ty)?;
                    values.push(x);
                }
                Property::List { count, item, .. } => {
                    let n = self.list_len(count, item)?;
                    list.clear();
                    for _ in 0..n {
                        let x = self.scalar(item)?;
                        list.push(x);
                    }
                    values.push(f64::NAN);
                }
            }
        }
        self.end_element()
    }

    /// Reads one face: its vertex index list and, if `tc` is given, its texcoord list.
    fn read_face(
        &mut self,
        el: &Element,
        vi: usize,
        tc: Option<usize>,
        values: &mut Vec<f64>,
        idx: &mut Vec<u64>,
        tcs: &mut Vec<f64>,
    ) -> Result<(), String> {
        values.clear();
        for (k, p) in el.props.iter().enumerate() {
            match *p {
                Property::Scalar { ty, .. } => {
                    self.scalar(ty)?;
                }
                Property::List { count, item, .. } => {
                    let n = self.list_len(count, item)?;
                    for _ in 0..n {
                        let x = self.scalar(item)?;
                        if k == vi {
                            if !item.is_integer() {
                                return Err(
                                    "vertex_indices must have an integer item type".to_string()
                                );
                            }
                            if x < 0.0 {
                                return Err(format!("negative vertex index {x}"));
                            }
                            idx.push(x as u64);
                        } else if Some(k) == tc {
                            tcs.push(x);
                        }
                    }
                }
            }
        }
        self.end_element()
    }
}
