//! `resolve` with a thickness: the result is intersection-free and every two triangles sharing
//! no vertex are at least the thickness apart, measured here by brute force over every pair with
//! distance code of this file's own; and a thickness the mesh cannot allow is refused by the
//! command with exit 1.

use std::process::Command;
use untangle::gia::analyze;
use untangle::mesh::Mesh;
use untangle::resolve::{resolve, ResolveOptions};

type P = [f64; 3];

fn sub(a: P, b: P) -> P {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn dot(a: P, b: P) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn lerp(a: P, b: P, t: f64) -> P {
    [0, 1, 2].map(|k| a[k] + t * (b[k] - a[k]))
}
fn dist(a: P, b: P) -> f64 {
    dot(sub(a, b), sub(a, b)).sqrt()
}

fn point_segment(p: P, a: P, b: P) -> f64 {
    let ab = sub(b, a);
    let t = (dot(sub(p, a), ab) / dot(ab, ab)).clamp(0.0, 1.0);
    dist(p, lerp(a, b, t))
}

/// Point to triangle: to the plane when the foot is inside, else to the nearest edge.
fn point_triangle(p: P, [a, b, c]: [P; 3]) -> f64 {
    let (u, v) = (sub(b, a), sub(c, a));
    let n = [
        u[1] * v[2] - u[2] * v[1],
        u[2] * v[0] - u[0] * v[2],
        u[0] * v[1] - u[1] * v[0],
    ];
    let nn = dot(n, n);
    let h = dot(sub(p, a), n) / nn;
    let foot = [0, 1, 2].map(|k| p[k] - h * n[k]);
    let inside = [(a, b), (b, c), (c, a)].iter().all(|&(x, y)| {
        let (e, w) = (sub(y, x), sub(foot, x));
        let cr = [
            e[1] * w[2] - e[2] * w[1],
            e[2] * w[0] - e[0] * w[2],
            e[0] * w[1] - e[1] * w[0],
        ];
        dot(cr, n) >= 0.0
    });
    if inside {
        h.abs() * nn.sqrt()
    } else {
        point_segment(p, a, b)
            .min(point_segment(p, b, c))
            .min(point_segment(p, c, a))
    }
}

/// Segment to segment: the distance from a point of the first to the second is convex along
/// the first, so a ternary search finds its minimum.
fn segment_segment(a: P, b: P, c: P, d: P) -> f64 {
    let f = |s: f64| point_segment(lerp(a, b, s), c, d);
    let (mut lo, mut hi) = (0.0, 1.0);
    for _ in 0..200 {
        let (m1, m2) = (lo + (hi - lo) / 3.0, hi - (hi - lo) / 3.0);
        if f(m1) < f(m2) {
            hi = m2;
        } else {
            lo = m1;
        }
    }
    f(0.5 * (lo + hi)).min(f(0.0)).min(f(1.0))
}

/// The distance of two triangles that do not intersect.
fn triangle_distance(a: [P; 3], b: [P; 3]) -> f64 {
    let mut d = f64::INFINITY;
    for k in 0..3 {
        d = d.min(point_triangle(a[k], b)).min(point_triangle(b[k], a));
        for j in 0..3 {
            d = d.min(segment_segment(a[k], a[(k + 1) % 3], b[j], b[(j + 1) % 3]));
        }
    }
    d
}

/// The smallest distance between two triangles of `m` that share no vertex (every pair).
fn min_distance(m: &Mesh) -> f64 {
    let mut d = f64::INFINITY;
    for s in 0..m.triangle_count() {
        for t in s + 1..m.triangle_count() {
            let (ts, tt) = (m.triangles[s], m.triangles[t]);
            if ts.iter().any(|v| tt.contains(v)) {
                continue;
            }
            d = d.min(triangle_distance(
                m.triangle_points(s),
                m.triangle_points(t),
            ));
        }
    }
    d
}

#[test]
fn a_thickness_is_met_on_small_scenes() {
    for (name, size, h) in [
        ("slotted_cards", 8, 0.03),
        ("crease_bli", 10, 0.02),
        ("folded_flap_through", 16, 0.01),
    ] {
        let mesh = untangle::scenes::build(name, Some(size)).unwrap();
        let plain = resolve(&mesh, &ResolveOptions::default(), |_| {}).unwrap();
        assert!(plain.summary.clean, "{name}");
        let before = min_distance(&plain.mesh);
        assert!(
            before < h,
            "{name}: already {before} apart without a thickness"
        );
        let opts = ResolveOptions {
            thickness: Some(h),
            ..Default::default()
        };
        let out = resolve(&mesh, &opts, |_| {}).unwrap();
        let s = &out.summary;
        let t = s.thickness.as_ref().expect("a thickness report");
        assert!(s.clean && t.met, "{name}: {s:?}");
        assert!(analyze(&out.mesh).unwrap().is_clean(), "{name}");
        let after = min_distance(&out.mesh);
        assert!(after >= h, "{name}: {after} < {h}");
        let said = t.min_distance.unwrap_or(2.0 * h);
        assert!(
            (said - after).abs() <= 1e-9 * h || (t.min_distance.is_none() && after >= 2.0 * h),
            "{name}: says {said}, is {after}"
        );
        assert!(
            t.rms_edge_change < 0.02,
            "{name}: the separation changed edges by {}",
            t.rms_edge_change
        );
        eprintln!("{name}: {before} -> {after} ({t:?})");
    }
}

#[test]
fn a_thickness_the_triangles_cannot_allow_exits_1_and_says_how_far() {
    let dir = std::env::temp_dir().join(format!("untangle-thickness-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (src, dst) = (dir.join("cards.obj"), dir.join("out.obj"));
    let bin = env!("CARGO_BIN_EXE_untangle");
    let ok = Command::new(bin)
        .args(["scene", "slotted_cards", "--size", "8", "-o"])
        .arg(&src)
        .status()
        .unwrap();
    assert!(ok.success());
    // The cards' triangles are about 0.1 high: 0.5 cannot be met without stretching them.
    let out = Command::new(bin)
        .arg("resolve")
        .arg(&src)
        .arg("-o")
        .arg(&dst)
        .args(["--thickness", "0.5", "--json"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1), "{out:?}");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("NOT met: got to"), "{err}");
    assert!(err.contains("stretching"), "{err}");
    let last = String::from_utf8_lossy(&out.stdout)
        .lines()
        .last()
        .unwrap()
        .to_string();
    let v: serde_json::Value = serde_json::from_str(&last).unwrap();
    assert_eq!(v["summary"]["thickness"]["met"], false, "{last}");
    // And a thickness it allows: exit 0, saying so.
    let out = Command::new(bin)
        .arg("resolve")
        .arg(&src)
        .arg("-o")
        .arg(&dst)
        .args(["--thickness", "0.03"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0), "{out:?}");
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("thickness 0.03 met"), "{text}");
    // Not a positive number: bad input.
    let out = Command::new(bin)
        .arg("resolve")
        .arg(&src)
        .arg("-o")
        .arg(&dst)
        .args(["--thickness", "0"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2), "{out:?}");
    let _ = std::fs::remove_dir_all(&dir);
}
