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
struct Corner {
    v: u64,
    vt: Option<u64>,
}

/// Parses OBJ text into a mesh and the lines its elements came from. The mesh is not validated
/// beyond what parsing needs (index ranges); see [`super::read_obj`].
pub(crate) fn parse_obj<R: BufRead>(
    mut reader: R,
    file: &str,
) -> Result<(Mesh, SourceMap), ReadError> {
    let syntax = |line: usize, message: String| ReadError::Syntax {
        file: file.to_string(),
        at: Location::Lines(vec![line]),
        message,
    };
    let mut mesh = Mesh::default();
    let mut map = SourceMap {
        lines: true,
        ..SourceMap::default()
    };
    let mut face_of: Vec<u32> = Vec::new();
    let mut faces = 0u32;
    // Faces whose uv indices are still to be range-checked: (triangle corners, line).
    let mut tri_vt: Vec<[u64; 3]> = Vec::new();
    let mut tri_v: Vec<[u64; 3]> = Vec::new();
    let mut missing_uv: Option<(usize, usize)> = None; // (triangle, line)

    let mut buf: Vec<u8> = Vec::new();
    let mut text = String::new();
    let mut line_no = 0usize;
    let mut corners: Vec<Corner> = Vec::new();
    loop {
        // Assemble one logical line (joining `\` continuations).
        text.clear();
        let start_line = line_no + 1;
        let mut eof = false;
        loop {
            buf.clear();
            let n = reader
                .read_until(b'\n', &mut buf)
                .map_err(|e| ReadError::Io {
                    file: file.to_string(),
                    source: e,
                })?;
            if n == 0 {
                eof = true;
                break;
            }
            line_no += 1;
            while matches!(buf.last(), Some(b'\n' | b'\r')) {
                buf.pop();
            }
            let s = String::from_utf8_lossy(&buf);
            if let Some(head) = s.strip_suffix('\\') {
                text.push_str(head);
                text.push(' ');
                continue;
            }
            text.push_str(&s);
            break;
        }
        if eof && text.is_empty() {
            break;
        }
        let content = match text.find('#') {
            Some(i) => &text[..i],
            None => &text[..],
        };
        let mut tok = content.split_ascii_whitespace();
        let Some(keyword) = tok.next() else {
            if eof {
                break;
            }
            continue;
        };
        match keyword {
            "v" => {
                let mut p = [0.0; 3];
                for (k, slot) in p.iter_mut().enumerate() {
                    let t = tok.next().ok_or_else(|| {
                        syntax(
                            start_line,
                            format!("`v` needs 3 coordinates (x y z), found {k}"),
                        )
                    })?;
                    *slot = parse_number(t).ok_or_else(|| {
                        syntax(
                            start_line,
                            format!("vertex coordinate `{t}` is not a number"),
                        )
                    })?;
                }
                // An optional w, or vertex colours, may follow; they must still be numbers.
                for t in tok {
                    parse_number(t).ok_or_else(|| {
                        syntax(start_line, format!("vertex value `{t}` is not a number"))
                    })?;
                }
                if mesh.positions.len() >= u32::MAX as usize {
                    return Err(ReadError::Mesh {
                        file: file.to_string(),
                        at: Location::Lines(vec![start_line]),
                        source: MeshError::TooLarge {
                            what: "vertices",
                            count: mesh.positions.len() + 1,
                            limit: u32::MAX as usize - 1,
                        },
                    });
                }
                mesh.positions.push(p);
                map.vertex.push(start_line as u32);
            }
            "vt" => {
                let mut uv = [0.0; 2];
                let mut n = 0;
                for t in tok {
                    let x = parse_number(t).ok_or_else(|| {
                        syntax(
                            start_line,
                            format!("texture coordinate `{t}` is not a number"),
                        )
                    })?;
                    if n < 2 {
                        uv[n] = x;
                    }
                    n += 1;
                }
                if n == 0 {
                    return Err(syntax(
                        start_line,
                        "`vt` needs texture coordinates (u v)".to_string(),
                    ));
                }
                if mesh.uvs.len() >= u32::MAX as usize {
                    return Err(ReadError::Mesh {
                        file: file.to_string(),
                        at: Location::Lines(vec![start_line]),
                        source: MeshError::TooLarge {
                            what: "uvs",
                            count: mesh.uvs.len() + 1,
                            limit: u32::MAX as usize - 1,
                        },
                    });
                }
                mesh.uvs.push(uv);
                map.uv.push(start_line as u32);
            }
            "f" => {
                corners.clear();
                for t in tok {
                    corners.push(parse_corner(
                        t,
                        mesh.positions.len(),
                        mesh.uvs.len(),
                        start_line,
                        &syntax,
                    )?);
                }
                if corners.len() < 3 {
                    return Err(syntax(
                        start_line,
                        format!(
                            "face has {} corner{}; a face needs at least 3",
                            corners.len(),
                            if corners.len() == 1 { "" } else { "s" }
                        ),
                    ));
                }
                for k in 1..corners.len() - 1 {
                    let c = [&corners[0], &corners[k], &corners[k + 1]];
                    let t = tri_v.len();
                    tri_v.push([c[0].v, c[1].v, c[2].v]);
                    match (c[0].vt, c[1].vt, c[2].vt) {
                        (Some(a), Some(b), Some(c)) => tri_vt.push([a, b, c]),
                        _ => {
                            missing_uv.get_or_insert((t, start_line));
                            tri_vt.push([0; 3]);
                        }
                    }
                    if tri_v.len() > u32::MAX as usize {
                        return Err(ReadError::Mesh {
                            file: file.to_string(),
                            at: Location::Lines(vec![start_line]),
                            source: MeshError::TooLarge {
                                what: "triangles",
                                count: tri_v.len(),
                                limit: u32::MAX as usize,
                            },
                        });
                    }
                    map.triangle.push(start_line as u32);
                    face_of.push(faces);
                }
                faces = faces.saturating_add(1);
            }
            "vn" | "vp" => {
                for t in tok {
                    parse_number(t).ok_or_else(|| {
                        syntax(
                            start_line,
                            format!("`{keyword}` value `{t}` is not a number"),
                        )
                    })?;
                }
            }
            // Grouping, materials, smoothing, lines, points, free-form geometry: not cloth.
            _ => {}
        }
        if eof {
            break;
        }
    }

    map.face = Some(face_of);
    // Range checks against the final counts (positive indices may refer ahead).
    let nv = mesh.positions.len();
    let nuv = mesh.uvs.len();
    mesh.triangles.reserve_exact(tri_v.len());
    for (t, tri) in tri_v.iter().enumerate() {
        let mut out = [0u32; 3];
        for (k, &v) in tri.iter().enumerate() {
            if v >= nv as u64 {
                return Err(syntax(
                    map.triangle[t] as usize,
                    format!(
                        "face refers to vertex {} but only {nv} vertices are defined",
                        v + 1
                    ),
                ));
            }
            out[k] = v as u32;
        }
        mesh.triangles.push(out);
    }
    if let Some((triangle, line)) = missing_uv {
        let source = MeshError::MissingUvs { triangle };
        return Err(ReadError::MeshInFile {
            file: file.to_string(),
            at: Location::Lines(vec![line]),
            message: map
                .in_file_terms(&source)
                .unwrap_or_else(|| source.to_string())
                .into(),
            source: Box::new(source),
        });
    }
    mesh.tri_uvs.reserve_exact(tri_vt.len());
    for (t, tri) in tri_vt.iter().enumerate() {
        let mut out = [0u32; 3];
        for (k, &u) in tri.iter().enumerate() {
            if u >= nuv as u64 {
                return Err(syntax(
                    map.triangle[t] as usize,
                    format!(
                        "face refers to texture coordinate {} but only {nuv} are defined (`vt` lines)",
                        u + 1
                    ),
                ));
            }
            out[k] = u as u32;
        }
        mesh.tri_uvs.push(out);
    }
    Ok((mesh, map))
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
