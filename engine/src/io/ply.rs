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

/// Builds the errors of one file.
#[derive(Clone, Copy)]
struct Errors<'a> {
    file: &'a str,
}

impl Errors<'_> {
    fn at(self, at: Location, message: String) -> ReadError {
        ReadError::Syntax {
            file: self.file.to_string(),
            at,
            message,
        }
    }

    fn line(self, line: usize, message: String) -> ReadError {
        self.at(Location::Lines(vec![line]), message)
    }
}

/// What the header declares, and where the body starts.
struct Header {
    format: Format,
    elements: Vec<Element>,
    /// Byte offset of the first byte after `end_header`'s line.
    body_start: usize,
    /// Lines of the header, `end_header`'s included.
    lines: usize,
}

/// The elements read from the body, before the faces become triangles.
#[derive(Default)]
struct BodyData {
    /// Positions, and the per-vertex uvs if the vertex element has them.
    mesh: Mesh,
    map: SourceMap,
    have_vertices: bool,
    vertex_uv_ok: bool,
    corner_uvs: bool,
    /// Each face's vertex indices and, with a `texcoord` list, its corner uvs.
    faces: Vec<(Vec<u64>, Option<Vec<f64>>)>,
    /// Each face's line (ASCII) or index (binary).
    face_locs: Vec<u32>,
}

/// Parses a PLY file (its whole bytes) into a mesh and where its elements came from. The mesh is
/// not validated beyond index ranges; see [`super::read_ply`].
pub(crate) fn parse_ply(data: &[u8], file: &str) -> Result<(Mesh, SourceMap), ReadError> {
    let errors = Errors { file };
    let header = parse_header(data, errors)?;
    check_counts(&header, data.len(), errors)?;
    let body = read_body(data, &header, errors)?;
    assemble(body, &header, errors)
}

/// The header line starting at `pos` (without its line break), moving `pos` past it.
fn next_header_line(data: &[u8], pos: &mut usize) -> Option<String> {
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
    Some(String::from_utf8_lossy(l).into_owned())
}

fn parse_header(data: &[u8], e: Errors<'_>) -> Result<Header, ReadError> {
    let mut pos = 0usize;
    match next_header_line(data, &mut pos) {
        Some(l) if l.trim_end() == "ply" => {}
        _ => {
            return Err(e.line(
                1,
                "not a PLY file: the first line must be `ply`".to_string(),
            ))
        }
    }
    let mut format = None;
    let mut elements: Vec<Element> = Vec::new();
    let mut lines = 1usize;
    loop {
        let Some(l) = next_header_line(data, &mut pos) else {
            return Err(e.at(
                Location::File,
                "PLY header has no `end_header` line".to_string(),
            ));
        };
        lines += 1;
        if parse_header_line(&l, lines, &mut format, &mut elements, e)? {
            break;
        }
    }
    let Some(format) = format else {
        return Err(e.at(
            Location::File,
            "PLY header has no `format` line".to_string(),
        ));
    };
    Ok(Header {
        format,
        elements,
        body_start: pos,
        lines,
    })
}

/// Parses header line `ln` into `format` or `elements`; `true` at `end_header`.
fn parse_header_line(
    l: &str,
    ln: usize,
    format: &mut Option<Format>,
    elements: &mut Vec<Element>,
    e: Errors<'_>,
) -> Result<bool, ReadError> {
    let mut tok = l.split_ascii_whitespace();
    match tok.next() {
        None | Some("comment") | Some("obj_info") => {}
        Some("format") => {
            *format = Some(match tok.next() {
                Some("ascii") => Format::Ascii,
                Some("binary_little_endian") => Format::BinaryLe,
                Some("binary_big_endian") => Format::BinaryBe,
                other => {
                    return Err(e.line(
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
                    e.line(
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
                return Err(e.line(ln, "`property` before any `element`".to_string()));
            };
            el.props.push(parse_property(&mut tok, ln, e)?);
        }
        Some("end_header") => return Ok(true),
        Some(other) => {
            return Err(e.line(ln, format!("unknown PLY header keyword `{other}`")));
        }
    }
    Ok(false)
}

/// The rest of a `property` line: `TYPE NAME` or `list COUNT ITEM NAME`.
fn parse_property<'t>(
    tok: &mut impl Iterator<Item = &'t str>,
    ln: usize,
    e: Errors<'_>,
) -> Result<Property, ReadError> {
    let ty = tok.next().unwrap_or("");
    let bad_type = |t: &str| e.line(ln, format!("unknown PLY property type `{t}`"));
    if ty != "list" {
        return Ok(Property::Scalar {
            ty: Scalar::parse(ty).ok_or_else(|| bad_type(ty))?,
            name: tok.next().unwrap_or("").to_string(),
        });
    }
    let c = tok.next().unwrap_or("");
    let count = Scalar::parse(c).ok_or_else(|| bad_type(c))?;
    if !count.is_integer() {
        return Err(e.line(ln, format!("list count type `{c}` must be an integer type")));
    }
    let i = tok.next().unwrap_or("");
    let item = Scalar::parse(i).ok_or_else(|| bad_type(i))?;
    Ok(Property::List {
        name: tok.next().unwrap_or("").to_string(),
        count,
        item,
    })
}

/// The declared elements must fit in the bytes that follow the header.
fn check_counts(h: &Header, len: usize, e: Errors<'_>) -> Result<(), ReadError> {
    let remaining = (len - h.body_start) as u64;
    let mut need: u64 = 0;
    for el in &h.elements {
        let min: u64 = el.props.iter().map(|p| p.min_size(h.format) as u64).sum();
        need = need.saturating_add(el.count.saturating_mul(min.max(1)));
        if need > remaining.saturating_add(1) {
            return Err(e.line(
                el.line,
                format!(
                    "header declares {} `{}` elements, but the file holds only {remaining} bytes of data after the header",
                    el.count, el.name
                ),
            ));
        }
    }
    Ok(())
}

/// Where element `i` of `el` is: its line (ASCII) or its index.
fn element_at(body: &Body, el: &Element, i: u64) -> Location {
    if body.format == Format::Ascii {
        Location::Lines(vec![body.line])
    } else {
        Location::Elements {
            element: el.name.clone(),
            indices: vec![i as usize],
        }
    }
}

/// Reads every element of the body: the first `vertex` element's positions and uvs, the first
/// non-empty `face` element's faces; the others are read past.
fn read_body(data: &[u8], h: &Header, e: Errors<'_>) -> Result<BodyData, ReadError> {
    let mut body = Body {
        data,
        pos: h.body_start,
        format: h.format,
        line: h.lines + 1,
    };
    let remaining = (data.len() - h.body_start) as u64;
    let mut out = BodyData {
        map: SourceMap {
            lines: h.format == Format::Ascii,
            ..SourceMap::default()
        },
        ..BodyData::default()
    };
    let (mut values, mut list) = (Vec::new(), Vec::new());
    for el in &h.elements {
        match el.name.as_str() {
            "vertex" if !out.have_vertices => read_vertices(&mut body, el, remaining, &mut out, e)?,
            "face" if out.faces.is_empty() => read_faces(&mut body, el, remaining, &mut out, e)?,
            _ => {
                for i in 0..el.count {
                    body.read_element(el, &mut values, &mut list)
                        .map_err(|m| e.at(element_at(&body, el, i), m))?;
                }
            }
        }
    }
    Ok(out)
}

/// Reads the vertex element `el`: positions, per-vertex uvs if it has them, and their sources.
fn read_vertices(
    body: &mut Body,
    el: &Element,
    remaining: u64,
    out: &mut BodyData,
    e: Errors<'_>,
) -> Result<(), ReadError> {
    out.have_vertices = true;
    let find = |n: &str| el.props.iter().position(|p| p.name() == n);
    let xyz = [find("x"), find("y"), find("z")];
    let [Some(ix), Some(iy), Some(iz)] = xyz else {
        return Err(e.line(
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
    out.vertex_uv_ok = uv.is_some();
    let (mesh, map) = (&mut out.mesh, &mut out.map);
    let cap = el.count.min(remaining) as usize;
    mesh.positions.reserve(cap);
    if uv.is_some() {
        mesh.uvs.reserve(cap);
    }
    map.vertex.reserve(cap);
    let ascii = body.format == Format::Ascii;
    let (mut values, mut list) = (Vec::new(), Vec::new());
    for i in 0..el.count {
        let line = body.line;
        body.read_element(el, &mut values, &mut list)
            .map_err(|m| e.at(element_at(body, el, i), m))?;
        mesh.positions.push([values[ix], values[iy], values[iz]]);
        if let Some((iu, iv)) = uv {
            mesh.uvs.push([values[iu], values[iv]]);
        }
        map.vertex.push(if ascii { line as u32 } else { i as u32 });
    }
    if ascii {
        map.uv = map.vertex.clone();
    }
    Ok(())
}

/// Reads the face element `el`: each face's vertex indices and, with a `texcoord` list, its
/// corner uvs.
fn read_faces(
    body: &mut Body,
    el: &Element,
    remaining: u64,
    out: &mut BodyData,
    e: Errors<'_>,
) -> Result<(), ReadError> {
    let find = |n: &str| el.props.iter().position(|p| p.name() == n);
    let Some(vi) = find("vertex_indices").or_else(|| find("vertex_index")) else {
        return Err(e.line(
            el.line,
            "face element needs a list property vertex_indices (or vertex_index)".to_string(),
        ));
    };
    if !matches!(el.props[vi], Property::List { .. }) {
        return Err(e.line(
            el.line,
            "face property vertex_indices must be a list".to_string(),
        ));
    }
    let tc = find("texcoord").filter(|&k| matches!(el.props[k], Property::List { .. }));
    out.corner_uvs = tc.is_some();
    out.faces.reserve(el.count.min(remaining) as usize);
    let ascii = body.format == Format::Ascii;
    let mut values = Vec::new();
    for i in 0..el.count {
        let line = body.line;
        let mut idx: Vec<u64> = Vec::new();
        let mut tcs: Vec<f64> = Vec::new();
        body.read_face(el, vi, tc, &mut values, &mut idx, &mut tcs)
            .map_err(|m| e.at(element_at(body, el, i), m))?;
        let at = || {
            if ascii {
                Location::Lines(vec![line])
            } else {
                element_at(body, el, i)
            }
        };
        if idx.len() < 3 {
            return Err(e.at(
                at(),
                format!("face has {} corners; a face needs at least 3", idx.len()),
            ));
        }
        if tc.is_some() && tcs.len() != 2 * idx.len() {
            return Err(e.at(
                at(),
                format!(
                    "face has {} corners but {} texcoord values (need two per corner)",
                    idx.len(),
                    tcs.len()
                ),
            ));
        }
        out.faces.push((idx, tc.map(|_| tcs)));
        out.face_locs
            .push(if ascii { line as u32 } else { i as u32 });
    }
    Ok(())
}

/// The faces as triangles (fans from each face's first corner), each with its corners' uvs:
/// the face's own `texcoord` values, or else the per-vertex uvs.
fn assemble(b: BodyData, h: &Header, e: Errors<'_>) -> Result<(Mesh, SourceMap), ReadError> {
    let BodyData {
        mut mesh,
        mut map,
        vertex_uv_ok,
        corner_uvs,
        faces,
        face_locs,
        ..
    } = b;
    let nv = mesh.positions.len();
    if !corner_uvs && !vertex_uv_ok && !faces.is_empty() {
        let at = h
            .elements
            .iter()
            .find(|e| e.name == "vertex")
            .map_or(Location::File, |e| Location::Lines(vec![e.line]));
        return Err(e.at(
            at,
            "missing uvs: the vertex element has no u,v (or s,t or texture_u,texture_v) properties and faces have no texcoord list; the analysis needs the cloth's 2D parameterization".to_string(),
        ));
    }
    let vertex_uvs = std::mem::take(&mut mesh.uvs);
    let mut uv_lines = Vec::new();
    for (f, ((idx, tcs), &loc)) in faces.iter().zip(&face_locs).enumerate() {
        let at = || face_at(h.format, loc, f);
        if let Some(&v) = idx.iter().find(|&&v| v >= nv as u64) {
            return Err(e.at(
                at(),
                format!("face refers to vertex {v} but only {nv} vertices are defined (PLY indices start at 0)"),
            ));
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
                    file: e.file.to_string(),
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
        if h.format != Format::Ascii {
            map.uv = map.vertex.clone();
        }
    }
    Ok((mesh, map))
}

/// Where face `f` (at `loc`, its line in ASCII) is.
fn face_at(format: Format, loc: u32, f: usize) -> Location {
    if format == Format::Ascii {
        Location::Lines(vec![loc as usize])
    } else {
        Location::Elements {
            element: "face".to_string(),
            indices: vec![f],
        }
    }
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
