//! Writing new positions into an OBJ as it was given: the input's faces (quads stay quads),
//! materials, groups, objects, smoothing groups, lines and comments are kept, line for line.
//!
//! Only three kinds of line change: each `v` line gets its vertex's new position (anything after
//! the three coordinates, a `w` or vertex colours, is kept); `vn` lines are dropped, since the
//! normals no longer fit the moved surface (importers recompute them); and face corners lose their
//! normal index (`v/vt/vn` becomes `v/vt`, `v//vn` becomes `v`). A line continued with `\` is
//! written joined. Numbers are printed in the shortest form that reads back to the same `f64`.

use std::io::{BufRead, Write};

/// Copies the OBJ text `input` to `out` with the `v` lines set to `positions` (one per `v` line,
/// in order); fails with [`std::io::ErrorKind::InvalidData`] when the counts differ.
pub fn rewrite_obj<R: BufRead, W: Write>(
    mut input: R,
    positions: &[[f64; 3]],
    out: W,
) -> std::io::Result<()> {
    let mut out = std::io::BufWriter::new(out);
    writeln!(
        out,
        "# untangle resolve: vertex positions moved, normals dropped (recompute them)"
    )?;
    let mut next = 0usize;
    let mut buf = Vec::new();
    let mut line = Vec::new();
    loop {
        let eof = next_logical_line(&mut input, &mut buf, &mut line)?;
        if eof && line.is_empty() {
            break;
        }
        let text = String::from_utf8_lossy(&line);
        let (body, comment) = match text.find('#') {
            Some(i) => (&text[..i], &text[i..]),
            None => (&text[..], ""),
        };
        let mut tok = body.split_ascii_whitespace();
        match tok.next() {
            Some("v") => {
                let Some(p) = positions.get(next) else {
                    return Err(mismatch(positions.len(), next + 1));
                };
                next += 1;
                write!(out, "v {:?} {:?} {:?}", p[0], p[1], p[2])?;
                for t in tok.skip(3) {
                    write!(out, " {t}")?;
                }
                end(&mut out, comment)?;
            }
            Some("vn") => {}
            Some("f") => {
                out.write_all(b"f")?;
                for corner in tok {
                    let mut parts = corner.split('/');
                    let v = parts.next().unwrap_or("");
                    match parts.next() {
                        Some(vt) if !vt.is_empty() => write!(out, " {v}/{vt}")?,
                        _ => write!(out, " {v}")?,
                    }
                }
                end(&mut out, comment)?;
            }
            _ => {
                out.write_all(&line)?;
                out.write_all(b"\n")?;
            }
        }
        if eof {
            break;
        }
    }
    if next != positions.len() {
        return Err(mismatch(positions.len(), next));
    }
    out.flush()
}

/// Reads one logical line into `line` (`\` continuations joined, the line break dropped);
/// returns whether the input ended.
fn next_logical_line<R: BufRead>(
    input: &mut R,
    buf: &mut Vec<u8>,
    line: &mut Vec<u8>,
) -> std::io::Result<bool> {
    line.clear();
    loop {
        buf.clear();
        if input.read_until(b'\n', buf)? == 0 {
            return Ok(true);
        }
        while matches!(buf.last(), Some(b'\n' | b'\r')) {
            buf.pop();
        }
        if buf.last() == Some(&b'\\') {
            buf.pop();
            line.extend_from_slice(buf);
            line.push(b' ');
            continue;
        }
        line.extend_from_slice(buf);
        return Ok(false);
    }
}

/// Ends a rewritten line, keeping its comment.
fn end<W: Write>(out: &mut W, comment: &str) -> std::io::Result<()> {
    if comment.is_empty() {
        writeln!(out)
    } else {
        writeln!(out, " {comment}")
    }
}

fn mismatch(positions: usize, lines: usize) -> std::io::Error {
    std::io::Error::new(
        std::io::ErrorKind::InvalidData,
        format!("the OBJ has {lines} or more `v` lines for {positions} positions"),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keeps_everything_but_positions_and_normals() {
        let input =
            "# CLO\nmtllib a.mtl\no shirt\nv 0 0 0\nv 1 0 0 0.5 0.5 0.5\nv 1 1 0\nv 0 1 0\n\
                     vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvn 0 0 1\ng front\nusemtl cotton\ns 1\n\
                     f 1/1/1 2/2/1 3/3/1 4/4/1 # a quad\nf 1//1 3//1 4//1\nl 1 2\n";
        let p = [
            [0.5, 0.0, 0.0],
            [1.0, 0.0, 0.25],
            [1.0, 1.0, 0.0],
            [0.0, 1.0, 0.0],
        ];
        let mut out = Vec::new();
        rewrite_obj(input.as_bytes(), &p, &mut out).unwrap();
        let out = String::from_utf8(out).unwrap();
        let lines: Vec<&str> = out.lines().skip(1).collect();
        assert_eq!(
            lines,
            [
                "# CLO",
                "mtllib a.mtl",
                "o shirt",
                "v 0.5 0.0 0.0",
                "v 1.0 0.0 0.25 0.5 0.5 0.5",
                "v 1.0 1.0 0.0",
                "v 0.0 1.0 0.0",
                "vt 0 0",
                "vt 1 0",
                "vt 1 1",
                "vt 0 1",
                "g front",
                "usemtl cotton",
                "s 1",
                "f 1/1 2/2 3/3 4/4 # a quad",
                "f 1 3 4",
                "l 1 2",
            ]
        );
    }

    #[test]
    fn a_position_count_that_does_not_fit_is_an_error() {
        let mut out = Vec::new();
        let e = rewrite_obj("v 0 0 0\nv 1 0 0\n".as_bytes(), &[[0.0; 3]], &mut out).unwrap_err();
        assert_eq!(e.kind(), std::io::ErrorKind::InvalidData);
        let e = rewrite_obj("v 0 0 0\n".as_bytes(), &[[0.0; 3]; 2], &mut out).unwrap_err();
        assert_eq!(e.kind(), std::io::ErrorKind::InvalidData);
    }
}
