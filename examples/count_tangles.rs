//! TEMPORARY development check (until the GIA core lands): counts intersecting triangle pairs
//! (not sharing a vertex) in each frame of a recording by brute force with exact predicates, to
//! see whether a mock scene tangles by itself. `cargo run --release --example count_tangles FILE`.

use robust::{orient3d, Coord3D};
use untangle::mock::{read_recording, Record};

fn c(p: [f32; 3]) -> Coord3D<f64> {
    Coord3D {
        x: p[0] as f64,
        y: p[1] as f64,
        z: p[2] as f64,
    }
}

fn seg_hits_tri(p: [f32; 3], q: [f32; 3], t: [[f32; 3]; 3]) -> bool {
    let (a, b, cc) = (c(t[0]), c(t[1]), c(t[2]));
    let sp = orient3d(a, b, cc, c(p));
    let sq = orient3d(a, b, cc, c(q));
    if sp == 0.0 || sq == 0.0 || (sp > 0.0) == (sq > 0.0) {
        return false;
    }
    let s1 = orient3d(c(p), c(q), a, b);
    let s2 = orient3d(c(p), c(q), b, cc);
    let s3 = orient3d(c(p), c(q), cc, a);
    (s1 > 0.0 && s2 > 0.0 && s3 > 0.0) || (s1 < 0.0 && s2 < 0.0 && s3 < 0.0)
}

fn main() {
    let path = std::env::args().nth(1).expect("recording");
    let (_, recs) = read_recording(std::path::Path::new(&path)).unwrap();
    let mut tris = vec![];
    for r in recs {
        match r {
            Record::Mesh { triangles, .. } => tris = triangles,
            Record::Frame { frame, positions } if frame % 20 == 0 => {
                let pts = |t: [u32; 3]| {
                    [
                        positions[t[0] as usize],
                        positions[t[1] as usize],
                        positions[t[2] as usize],
                    ]
                };
                let mut n = 0;
                for i in 0..tris.len() {
                    for j in i + 1..tris.len() {
                        let (a, b) = (tris[i], tris[j]);
                        if a.iter().any(|v| b.contains(v)) {
                            continue;
                        }
                        let (ta, tb) = (pts(a), pts(b));
                        let hit = (0..3).any(|k| seg_hits_tri(ta[k], ta[(k + 1) % 3], tb))
                            || (0..3).any(|k| seg_hits_tri(tb[k], tb[(k + 1) % 3], ta));
                        n += hit as usize;
                    }
                }
                println!("frame {frame}: {n} intersecting pairs");
            }
            _ => {}
        }
    }
}
