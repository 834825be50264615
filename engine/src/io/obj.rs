//! Wavefront OBJ: reading (`v`, `vt`, `f`) and writing.
//!
//! Reading keeps each face corner's uv index (`f v/vt`), so a face may index its uvs
//! differently from its positions (a uv seam, see [`crate::mesh`]). Polygons with more than three
//! corners are split into a fan from their first corner (exact for convex polygons, which is what
//! exporters write). Indices may be positive (1-based) or negative (relative to the end of the
//! list so far). Normals (`vn`, the third index of a corner) are parsed for syntax and ignored, as
//! are `o`, `g`, `s`, `usemtl`, `mtllib`, `l`, `p` and other statements. A line ending in `\`
//! continues on the next line.

use super::error::{Location, ReadError, SourceMap};
use crate::mesh::{Mesh, MeshError};
use std::io::{BufRead, Write};

/// One face corner: vertex index, uv index, both resolved to 0-based but not yet range-checked
/// against the final counts (positive indices may refer ahead).
#[derive(Debug, PartialEq)]
struct Corner {
    v: u64,
    vt: Option<u64>,
}

/// Parses OBJ text into a mesh and the lines its elements came from. The mesh is not validated
/// beyond what parsing needs (index ranges); see [`super::read_obj`].
pub(crate) fn parse_obj<R: BufRead>(reader: R, file: &str) -> Result<(Mesh, SourceMap), ReadError> {
    let mut lines = LogicalLines::new(reader, file)?;
    let mut b = Builder::new(file);
    while let Some(line) = lines.next_line() {
        let mut tok = lines.content().split_ascii_whitespace();
        let Some(keyword) = tok.next() else {
            continue;
        };
        match keyword {
            "v" => b.vertex(tok, line)?,
            "vt" => b.uv(tok, line)?,
            "f" => b.face(tok, line)?,
            "vn" | "vp" => {
                for t in tok {
                    parse_number(t).ok_or_else(|| {
                        b.syntax(line, format!("`{keyword}` value `{t}` is not a number"))
                    })?;
                }
            }
            // Grouping, materials, smoothing, lines, points, free-form geometry: not cloth.
            _ => {}
        }
    }
    b.finish()
}

/// The logical lines of OBJ text: physical lines joined where one ends in `\`. The text is read
/// whole and, when it is all UTF-8, each line is looked at where it lies; only a line joined from
/// several, or a line of a text that is not all UTF-8 (shown with U+FFFD), is copied.
struct LogicalLines {
    source: Source,
    /// Where the next physical line starts.
    pos: usize,
    /// The current line where it lies in the text (`Source::Utf8`), its line end cut off...
    cur: std::ops::Range<usize>,
    /// ...or, when `copied`, here.
    text: String,
    copied: bool,
    /// Physical lines read so far.
    line_no: usize,
}

/// The whole text: UTF-8 (checked once), or bytes that are not.
enum Source {
    Utf8(String),
    Bytes(Vec<u8>),
}

impl LogicalLines {
    fn new(mut reader: impl BufRead, file: &str) -> Result<Self, ReadError> {
        let mut data = Vec::new();
        reader.read_to_end(&mut data).map_err(|e| ReadError::Io {
            file: file.to_string(),
            source: e,
        })?;
        let source = match String::from_utf8(data) {
            Ok(text) => Source::Utf8(text),
            Err(e) => Source::Bytes(e.into_bytes()),
        };
        Ok(LogicalLines {
            source,
            pos: 0,
            cur: 0..0,
            text: String::new(),
            copied: false,
            line_no: 0,
        })
    }

    /// Reads the next logical line; returns its first physical line's number (1-based), or
    /// `None` at the end of the text.
    fn next_line(&mut self) -> Option<usize> {
        let (data, utf8) = match &self.source {
            Source::Utf8(text) => (text.as_bytes(), true),
            Source::Bytes(bytes) => (&bytes[..], false),
        };
        if self.pos >= data.len() {
            return None;
        }
        let start_line = self.line_no + 1;
        self.text.clear();
        self.copied = false;
        while self.pos < data.len() {
            let rest = &data[self.pos..];
            let len = memchr::memchr(b'\n', rest).unwrap_or(rest.len());
            let mut line = self.pos..self.pos + len;
            self.pos += (len + 1).min(rest.len());
            self.line_no += 1;
            while line.end > line.start && matches!(data[line.end - 1], b'\n' | b'\r') {
                line.end -= 1;
            }
            let bytes = &data[line.clone()];
            if let Some(head) = bytes.strip_suffix(b"\\") {
                self.text.push_str(&String::from_utf8_lossy(head));
                self.text.push(' ');
                self.copied = true;
                continue;
            }
            if self.copied || !utf8 {
                self.text.push_str(&String::from_utf8_lossy(bytes));
                self.copied = true;
            } else {
                self.cur = line;
            }
            break;
        }
        Some(start_line)
    }

    /// The current logical line without its comment.
    fn content(&self) -> &str {
        let line: &str = match (&self.source, self.copied) {
            // Cut at ASCII bytes (line ends), so at character boundaries.
            (Source::Utf8(text), false) => &text[self.cur.clone()],
            _ => &self.text,
        };
        match memchr::memchr(b'#', line.as_bytes()) {
            Some(i) => &line[..i],
            None => line,
        }
    }
}

/// The mesh as the statements build it, with face indices still to be range-checked.
struct Builder<'f> {
    file: &'f str,
    mesh: Mesh,
    map: SourceMap,
    face_of: Vec<u32>,
    faces: u32,
    /// Each triangle's vertex and uv indices (0-based, not yet range-checked).
    tri_v: Vec<[u64; 3]>,
    tri_vt: Vec<[u64; 3]>,
    /// The first triangle without uvs, and its line.
    missing_uv: Option<(usize, usize)>,
    corners: Vec<Corner>,
}

impl<'f> Builder<'f> {
    fn new(file: &'f str) -> Self {
        Builder {
            file,
            mesh: Mesh::default(),
            map: SourceMap {
                lines: true,
                ..SourceMap::default()
            },
            face_of: Vec::new(),
            faces: 0,
            tri_v: Vec::new(),
            tri_vt: Vec::new(),
            missing_uv: None,
            corners: Vec::new(),
        }
    }

    fn syntax(&self, line: usize, message: String) -> ReadError {
        syntax_error(self.file, line, message)
    }

    /// More `what` than `u32` indices reach, at `line`.
    fn too_large(&self, line: usize, what: &'static str, count: usize, limit: usize) -> ReadError {
        ReadError::Mesh {
            file: self.file.to_string(),
            at: Location::Lines(vec![line]),
            source: MeshError::TooLarge { what, count, limit },
        }
    }

    /// `v x y z [w | r g b]`.
    fn vertex<'t>(
        &mut self,
        mut tok: impl Iterator<Item = &'t str>,
        line: usize,
    ) -> Result<(), ReadError> {
        let mut p = [0.0; 3];
        for (k, slot) in p.iter_mut().enumerate() {
            let t = tok.next().ok_or_else(|| {
                self.syntax(line, format!("`v` needs 3 coordinates (x y z), found {k}"))
            })?;
            *slot = parse_number(t).ok_or_else(|| {
                self.syntax(line, format!("vertex coordinate `{t}` is not a number"))
            })?;
        }
        // An optional w, or vertex colours, may follow; they must still be numbers.
        for t in tok {
            parse_number(t)
                .ok_or_else(|| self.syntax(line, format!("vertex value `{t}` is not a number")))?;
        }
        let n = self.mesh.positions.len();
        if n >= u32::MAX as usize {
            return Err(self.too_large(line, "vertices", n + 1, u32::MAX as usize - 1));
        }
        self.mesh.positions.push(p);
        self.map.vertex.push(line as u32);
        Ok(())
    }

    /// `vt u [v [w]]`.
    fn uv<'t>(&mut self, tok: impl Iterator<Item = &'t str>, line: usize) -> Result<(), ReadError> {
        let mut uv = [0.0; 2];
        let mut n = 0;
        for t in tok {
            let x = parse_number(t).ok_or_else(|| {
                self.syntax(line, format!("texture coordinate `{t}` is not a number"))
            })?;
            if n < 2 {
                uv[n] = x;
            }
            n += 1;
        }
        if n == 0 {
            return Err(self.syntax(line, "`vt` needs texture coordinates (u v)".to_string()));
        }
        let count = self.mesh.uvs.len();
        if count >= u32::MAX as usize {
            return Err(self.too_large(line, "uvs", count + 1, u32::MAX as usize - 1));
        }
        self.mesh.uvs.push(uv);
        self.map.uv.push(line as u32);
        Ok(())
    }

    /// `f c1 c2 c3 ...`, split into a fan from its first corner.
    fn face<'t>(
        &mut self,
        tok: impl Iterator<Item = &'t str>,
        line: usize,
    ) -> Result<(), ReadError> {
        let syntax = |l: usize, m: String| syntax_error(self.file, l, m);
        let (nv, nuv) = (self.mesh.positions.len(), self.mesh.uvs.len());
        let mut corners = std::mem::take(&mut self.corners);
        corners.clear();
        for t in tok {
            corners.push(parse_corner(t, nv, nuv, line, &syntax)?);
        }
        if corners.len() < 3 {
            return Err(self.syntax(
                line,
                format!(
                    "face has {} corner{}; a face needs at least 3",
                    corners.len(),
                    if corners.len() == 1 { "" } else { "s" }
                ),
            ));
        }
        for k in 1..corners.len() - 1 {
            let c = [&corners[0], &corners[k], &corners[k + 1]];
            let t = self.tri_v.len();
            self.tri_v.push([c[0].v, c[1].v, c[2].v]);
            match (c[0].vt, c[1].vt, c[2].vt) {
                (Some(a), Some(b), Some(c)) => self.tri_vt.push([a, b, c]),
                _ => {
                    self.missing_uv.get_or_insert((t, line));
                    self.tri_vt.push([0; 3]);
                }
            }
            if self.tri_v.len() > u32::MAX as usize {
                let n = self.tri_v.len();
                return Err(self.too_large(line, "triangles", n, u32::MAX as usize));
            }
            self.map.triangle.push(line as u32);
            self.face_of.push(self.faces);
        }
        self.faces = self.faces.saturating_add(1);
        self.corners = corners;
        Ok(())
    }

    /// Range-checks the faces' indices against the final counts (positive indices may refer
    /// ahead) and gives the mesh.
    fn finish(mut self) -> Result<(Mesh, SourceMap), ReadError> {
        self.map.face = Some(std::mem::take(&mut self.face_of));
        let nv = self.mesh.positions.len();
        let nuv = self.mesh.uvs.len();
        let triangles = self.checked(&self.tri_v, nv, |v| {
            format!(
                "face refers to vertex {} but only {nv} vertices are defined",
                v + 1
            )
        })?;
        self.mesh.triangles = triangles;
        if let Some((triangle, line)) = self.missing_uv {
            let source = MeshError::MissingUvs { triangle };
            return Err(ReadError::MeshInFile {
                file: self.file.to_string(),
                at: Location::Lines(vec![line]),
                message: self
                    .map
                    .in_file_terms(&source)
                    .unwrap_or_else(|| source.to_string())
                    .into(),
                source: Box::new(source),
            });
        }
        let tri_uvs = self.checked(&self.tri_vt, nuv, |u| {
            format!(
                "face refers to texture coordinate {} but only {nuv} are defined (`vt` lines)",
                u + 1
            )
        })?;
        self.mesh.tri_uvs = tri_uvs;
        Ok((self.mesh, self.map))
    }

    /// `tris` as `u32` indices, each below `count`; the first that is not is an error at its
    /// face's line, `message` saying what it refers to.
    fn checked(
        &self,
        tris: &[[u64; 3]],
        count: usize,
        message: impl Fn(u64) -> String,
    ) -> Result<Vec<[u32; 3]>, ReadError> {
        let mut out = Vec::with_capacity(tris.len());
        for (t, tri) in tris.iter().enumerate() {
            if let Some(&i) = tri.iter().find(|&&i| i >= count as u64) {
                return Err(self.syntax(self.map.triangle[t] as usize, message(i)));
            }
            out.push(tri.map(|i| i as u32));
        }
        Ok(out)
    }
}

fn syntax_error(file: &str, line: usize, message: String) -> ReadError {
    ReadError::Syntax {
        file: file.to_string(),
        at: Location::Lines(vec![line]),
        message,
    }
}

/// A decimal number as OBJ writes them. Rust's parser also takes `nan`, `inf` and `infinity`;
/// those are kept so validation reports them as non-finite coordinates (at their line).
fn parse_number(t: &str) -> Option<f64> {
    t.parse::<f64>().ok()
}

/// One `v`, `v/vt`, `v/vt/vn` or `v//vn` corner, indices resolved to 0-based.
fn parse_corner(
    t: &str,
    nv: usize,
    nuv: usize,
    line: usize,
    syntax: &dyn Fn(usize, String) -> ReadError,
) -> Result<Corner, ReadError> {
    match quick_corner(t.as_bytes(), nv, nuv) {
        Some(c) => Ok(c),
        None => general_corner(t, nv, nuv, line, syntax),
    }
}

/// [`parse_corner`] for every corner, with the errors.
fn general_corner(
    t: &str,
    nv: usize,
    nuv: usize,
    line: usize,
    syntax: &dyn Fn(usize, String) -> ReadError,
) -> Result<Corner, ReadError> {
    let mut parts = t.split('/');
    let v = parts.next().unwrap_or("");
    let vt = parts.next();
    let vn = parts.next();
    if parts.next().is_some() {
        return Err(syntax(
            line,
            format!("face corner `{t}` has more than three indices (expected v, v/vt or v/vt/vn)"),
        ));
    }
    let v = resolve(v, nv, "vertex", "vertices", line, syntax)?
        .ok_or_else(|| syntax(line, format!("face corner `{t}` has no vertex index")))?;
    let vt = match vt {
        Some(s) => resolve(
            s,
            nuv,
            "texture coordinate",
            "texture coordinates",
            line,
            syntax,
        )?,
        None => None,
    };
    if let Some(s) = vn {
        if !s.is_empty() && s.parse::<i64>().is_err() {
            return Err(syntax(
                line,
                format!("normal index `{s}` is not an integer"),
            ));
        }
    }
    Ok(Corner { v, vt })
}

/// [`parse_corner`] for the corners garment files are made of (plain decimal indices in
/// range), in one pass over the bytes; `None` for anything else, which the general path then
/// reads or reports the same as ever.
#[inline]
fn quick_corner(t: &[u8], nv: usize, nuv: usize) -> Option<Corner> {
    /// Up to 18 decimal digits after an optional `-`, as an index resolved against `count`;
    /// `Some(None)` for an empty field.
    fn index(b: &[u8], count: usize) -> Option<Option<u64>> {
        if b.is_empty() {
            return Some(None);
        }
        let (neg, digits) = match b[0] {
            b'-' => (true, &b[1..]),
            _ => (false, b),
        };
        if digits.is_empty() || digits.len() > 18 {
            return None;
        }
        let mut i: u64 = 0;
        for &d in digits {
            if !d.is_ascii_digit() {
                return None;
            }
            i = i * 10 + u64::from(d - b'0');
        }
        match (i, neg) {
            (0, _) => None,
            (i, false) => Some(Some(i - 1)),
            (i, true) if i <= count as u64 => Some(Some(count as u64 - i)),
            _ => None,
        }
    }
    let mut fields = t.splitn(4, |&b| b == b'/');
    let v = index(fields.next()?, nv)??;
    let vt = match fields.next() {
        Some(f) => index(f, nuv)?,
        None => None,
    };
    if let Some(vn) = fields.next() {
        // A normal index only has to be an integer.
        index(vn, usize::MAX)?;
    }
    if fields.next().is_some() {
        return None;
    }
    Some(Corner { v, vt })
}

/// A 1-based or negative (relative) index to 0-based; `None` for an empty field (`v//vn`).
fn resolve(
    s: &str,
    count: usize,
    what: &str,
    whats: &str,
    line: usize,
    syntax: &dyn Fn(usize, String) -> ReadError,
) -> Result<Option<u64>, ReadError> {
    if s.is_empty() {
        return Ok(None);
    }
    let i: i64 = s.parse().map_err(|_| {
        syntax(
            line,
            format!("{what} index `{s}` is not an integer (or is too large)"),
        )
    })?;
    if i == 0 {
        return Err(syntax(
            line,
            format!("{what} index 0 is invalid: OBJ indices start at 1 (or count back from -1)"),
        ));
    }
    if i > 0 {
        return Ok(Some(i as u64 - 1));
    }
    let back = i.unsigned_abs();
    if back > count as u64 {
        return Err(syntax(
            line,
            format!(
                "face refers to {what} {i} (relative) but only {count} {whats} are defined before this line"
            ),
        ));
    }
    Ok(Some(count as u64 - back))
}

/// Writes `mesh` as OBJ: one `v` per position, one `vt` per uv, one `f v/vt v/vt v/vt` per
/// triangle. Numbers are printed in the shortest form that parses back to the same `f64`, so
/// writing and reading again gives a bit-identical mesh.
pub fn write_obj<W: Write>(mesh: &Mesh, out: W) -> std::io::Result<()> {
    let mut out = std::io::BufWriter::new(out);
    writeln!(
        out,
        "# untangle: {} vertices, {} uvs, {} triangles",
        mesh.positions.len(),
        mesh.uvs.len(),
        mesh.triangles.len()
    )?;
    for p in &mesh.positions {
        writeln!(out, "v {:?} {:?} {:?}", p[0], p[1], p[2])?;
    }
    for uv in &mesh.uvs {
        writeln!(out, "vt {:?} {:?}", uv[0], uv[1])?;
    }
    for (t, tri) in mesh.triangles.iter().enumerate() {
        match mesh.tri_uvs.get(t) {
            Some(uv) => writeln!(
                out,
                "f {}/{} {}/{} {}/{}",
                tri[0] as u64 + 1,
                uv[0] as u64 + 1,
                tri[1] as u64 + 1,
                uv[1] as u64 + 1,
                tri[2] as u64 + 1,
                uv[2] as u64 + 1
            )?,
            None => writeln!(
                out,
                "f {} {} {}",
                tri[0] as u64 + 1,
                tri[1] as u64 + 1,
                tri[2] as u64 + 1
            )?,
        }
    }
    out.flush()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The quick corner reader gives what the general one gives, and leaves to it every corner
    /// it cannot read (so the errors stay the general path's).
    #[test]
    fn quick_corners_agree_with_the_general_reader() {
        let syntax = |l: usize, m: String| syntax_error("t.obj", l, m);
        let samples = [
            "1",
            "7",
            "12/3",
            "12/3/9",
            "12//9",
            "-1",
            "-7",
            "-8",
            "-3/-2",
            "-3/-2/-1",
            "0",
            "0/1",
            "1/0",
            "",
            "/",
            "//",
            "1/",
            "1//",
            "1/2/",
            "+1",
            "01/002",
            "1/2/3/4",
            "a",
            "1/b",
            "1/2/c",
            "-",
            "--1",
            "1-",
            "99999999999999999999",
            "123456789012345678",
            "1234567890123456789",
            "5/-9",
            "5/-3/0",
            "1 ",
            "\u{e9}",
        ];
        let mut quick = 0;
        for t in samples {
            let general = general_corner(t, 7, 3, 1, &syntax);
            match quick_corner(t.as_bytes(), 7, 3) {
                Some(c) => {
                    quick += 1;
                    assert_eq!(general.ok(), Some(c), "`{t}`");
                }
                None => assert!(
                    general.is_err() || matches!(t, "+1" | "5/-3/0" | "1234567890123456789"),
                    "`{t}` is left to the general reader, which reads it"
                ),
            }
        }
        assert!(quick >= 10, "{quick}");
    }
}
