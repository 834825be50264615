//! The analysis against a brute-force reference, and its invariance.
//!
//! - Reference: on random small tangled meshes (random perturbations of small folded sheets),
//!   the intersecting pairs of `analyze` are exactly the pairs found by testing every pair of
//!   triangles that share no edge with the public exact test `gia::intersect_triangles`, and
//!   each pair's segment has the same end point features.
//! - Reference at scale: the same on sheets of thousands of triangles, from scratch and frame by
//!   frame on a kept analyzer while the sheet drifts and folds through itself (the reference there
//!   sweeps exact boxes instead of testing every pair).
//! - Symmetry: `intersect_triangles(a, b)` and `(b, a)` give the same segment up to order.
//! - Invariance: the same intersecting pairs and the same multiset of path kinds under exactly
//!   representable rigid motions (axis permutations, sign flips, translations by powers of
//!   two; coordinates are first snapped to a dyadic grid so that translation is exact), uniform
//!   scaling by powers of two, and renumbering of vertices and triangles (pairs mapped back).

use crate::tangles;
use std::collections::{BTreeMap, BTreeSet};
use untangle::gia::{analyze, intersect_triangles, Analysis, Feature, PathKind, Segment};

use tangles::{random_mesh, Rng};
use untangle::mesh::{Mesh, Topology};
use untangle::scenes;

fn shares_edge(m: &Mesh, a: usize, b: usize) -> bool {
    let tb = m.triangles[b];
    m.triangles[a].iter().filter(|v| tb.contains(v)).count() >= 2
}

/// Whether two segments have the same end points up to order: the same features exactly, and
/// at each feature the same world point (computed in floating point, so compared to within a
/// relative 1e-12; no decision depends on it).
fn same_ends(x: &Segment, y: &Segment) -> bool {
    let close = |p: [f64; 3], q: [f64; 3]| {
        let scale = p.iter().chain(&q).fold(1.0f64, |m, v| m.max(v.abs()));
        (0..3).all(|k| (p[k] - q[k]).abs() <= 1e-12 * scale)
    };
    let direct =
        x.ends == y.ends && close(x.points[0], y.points[0]) && close(x.points[1], y.points[1]);
    let swapped = x.ends == [y.ends[1], y.ends[0]]
        && close(x.points[0], y.points[1])
        && close(x.points[1], y.points[0]);
    direct || swapped
}

fn features(s: &Segment) -> BTreeSet<Feature> {
    s.ends.iter().copied().collect()
}

#[test]
fn analysis_matches_all_pairs_brute_force() {
    let mut total_pairs = 0;
    for seed in 0..24u64 {
        let m = random_mesh(seed);
        let topo = Topology::build(&m).unwrap();
        let a = analyze(&m).unwrap();
        let mut brute = BTreeMap::new();
        let n = m.triangle_count();
        for i in 0..n {
            for j in i + 1..n {
                if shares_edge(&m, i, j) {
                    continue;
                }
                if let Some(s) = intersect_triangles(&m, &topo, i as u32, j as u32) {
                    assert_eq!(s.tris, [i as u32, j as u32], "seed {seed}: tris ordered");
                    brute.insert([i as u32, j as u32], s);
                }
            }
        }
        let want: Vec<[u32; 2]> = brute.keys().copied().collect();
        assert_eq!(
            a.intersecting_pairs, want,
            "seed {seed}: pairs differ from brute force"
        );
        for s in &a.segments {
            let b = &brute[&s.tris];
            assert_eq!(
                features(s),
                features(b),
                "seed {seed}: segment {:?}",
                s.tris
            );
        }
        total_pairs += want.len();
    }
    assert!(
        total_pairs > 100,
        "the random meshes are tangled ({total_pairs} pairs)"
    );
}

#[test]
fn intersect_triangles_is_symmetric() {
    let mut hits = 0;
    for seed in 100..112u64 {
        let m = random_mesh(seed);
        let topo = Topology::build(&m).unwrap();
        let n = m.triangle_count() as u32;
        for i in 0..n {
            for j in 0..n {
                if i == j || shares_edge(&m, i as usize, j as usize) {
                    continue;
                }
                let ab = intersect_triangles(&m, &topo, i, j);
                let ba = intersect_triangles(&m, &topo, j, i);
                match (&ab, &ba) {
                    (None, None) => {}
                    (Some(x), Some(y)) => {
                        hits += 1;
                        assert_eq!(x.tris, y.tris, "seed {seed} ({i}, {j})");
                        assert!(same_ends(x, y), "seed {seed} ({i}, {j}): {x:?} vs {y:?}");
                    }
                    _ => panic!("seed {seed}: ({i}, {j}) and ({j}, {i}) disagree: {ab:?} {ba:?}"),
                }
            }
        }
    }
    assert!(hits > 0);
}

/// The sorted (kind, split) of every path.
fn kinds(a: &Analysis) -> Vec<(PathKind, Option<&'static str>)> {
    let mut k: Vec<_> = a
        .paths
        .iter()
        .map(|p| (p.kind, p.split_from.map(|s| s.name())))
        .collect();
    k.sort();
    k
}

/// Applies `f` to every position.
fn map_positions(m: &Mesh, f: impl Fn([f64; 3]) -> [f64; 3]) -> Mesh {
    let mut out = m.clone();
    for p in &mut out.positions {
        *p = f(*p);
    }
    out
}

fn check_same(name: &str, a: &Analysis, b: &Analysis) {
    assert_eq!(a.intersecting_pairs, b.intersecting_pairs, "{name}: pairs");
    assert_eq!(kinds(a), kinds(b), "{name}: path kinds");
}

/// Exact transforms of a mesh, by name.
fn exact_transforms(m: &Mesh) -> Vec<(String, Mesh)> {
    let mut out = Vec::new();
    let perms = [
        [0, 1, 2],
        [1, 2, 0],
        [2, 0, 1],
        [1, 0, 2],
        [0, 2, 1],
        [2, 1, 0],
    ];
    for (k, perm) in perms.iter().enumerate() {
        let signs = [
            if k & 1 == 0 { 1.0 } else { -1.0 },
            if k & 2 == 0 { 1.0 } else { -1.0 },
            if k >= 3 { -1.0 } else { 1.0 },
        ];
        out.push((
            format!("axes {perm:?} signs {signs:?}"),
            map_positions(m, |p| {
                [
                    signs[0] * p[perm[0]],
                    signs[1] * p[perm[1]],
                    signs[2] * p[perm[2]],
                ]
            }),
        ));
    }
    out.push((
        "translate (4, -1, 16)".into(),
        map_positions(m, |p| [p[0] + 4.0, p[1] - 1.0, p[2] + 16.0]),
    ));
    out.push((
        "translate (-0.5, 2, -8)".into(),
        map_positions(m, |p| [p[0] - 0.5, p[1] + 2.0, p[2] - 8.0]),
    ));
    out.push(("scale 8".into(), map_positions(m, |p| p.map(|x| x * 8.0))));
    out.push((
        "scale 1/1024".into(),
        map_positions(m, |p| p.map(|x| x / 1024.0)),
    ));
    out
}

/// Renumbers vertices and triangles at random and rotates each triangle's corners; returns the
/// new mesh and, for each new triangle, its old index.
fn renumber(m: &Mesh, rng: &mut Rng) -> (Mesh, Vec<u32>) {
    let nv = m.vertex_count();
    let nt = m.triangle_count();
    let shuffle = |n: usize, rng: &mut Rng| {
        let mut p: Vec<u32> = (0..n as u32).collect();
        for i in (1..n).rev() {
            p.swap(i, rng.below(i + 1));
        }
        p
    };
    let vperm = shuffle(nv, rng); // new vertex of old vertex v: vperm[v]
    let tnew_to_old = shuffle(nt, rng);
    let mut out = Mesh {
        positions: vec![[0.0; 3]; nv],
        uvs: vec![[0.0; 2]; nv],
        triangles: Vec::with_capacity(nt),
        tri_uvs: Vec::with_capacity(nt),
    };
    for (v, &new) in vperm.iter().enumerate() {
        out.positions[new as usize] = m.positions[v];
    }
    // uvs stay indexed per corner: keep the uv table, rotate the corners with the vertices.
    out.uvs = m.uvs.clone();
    for &old in &tnew_to_old {
        let t = m.triangles[old as usize];
        let u = m.tri_uvs[old as usize];
        let r = rng.below(3);
        out.triangles
            .push([0, 1, 2].map(|k| vperm[t[(k + r) % 3] as usize]));
        out.tri_uvs.push([0, 1, 2].map(|k| u[(k + r) % 3]));
    }
    (out, tnew_to_old)
}

fn map_pairs_back(a: &Analysis, new_to_old: &[u32]) -> Vec<[u32; 2]> {
    let mut v: Vec<[u32; 2]> = a
        .intersecting_pairs
        .iter()
        .map(|p| {
            let (x, y) = (new_to_old[p[0] as usize], new_to_old[p[1] as usize]);
            [x.min(y), x.max(y)]
        })
        .collect();
    v.sort_unstable();
    v
}

#[test]
fn analysis_is_invariant_under_exact_motions_scaling_and_renumbering() {
    let mut rng = Rng(7);
    for seed in 200..212u64 {
        let m = random_mesh(seed);
        let a = analyze(&m).unwrap();
        for (name, t) in exact_transforms(&m) {
            let b = analyze(&t).unwrap();
            check_same(&format!("seed {seed}, {name}"), &a, &b);
        }
        for round in 0..3 {
            let (r, new_to_old) = renumber(&m, &mut rng);
            let b = analyze(&r).unwrap();
            assert_eq!(
                map_pairs_back(&b, &new_to_old),
                a.intersecting_pairs,
                "seed {seed}, renumbering {round}: pairs"
            );
            assert_eq!(
                kinds(&a),
                kinds(&b),
                "seed {seed}, renumbering {round}: kinds"
            );
        }
    }
}

#[test]
fn scenes_are_invariant_under_exact_motions_and_renumbering() {
    // The built-in scenes are generic (no exact contacts) except the degenerate ones, and their
    // coordinates are not dyadic, so only the transforms exact for any float: permutations, sign
    // flips, power-of-two scaling.
    let mut rng = Rng(11);
    for name in [
        "folded_flap_through",
        "flap_edge_dip",
        "slotted_cards",
        "crease_bli",
        "fold_through_itself",
        "crease_eight",
        "crease_cross",
        "flat_floor",
    ] {
        let m = scenes::build(name, None).unwrap();
        let a = analyze(&m).unwrap();
        for (tname, t) in exact_transforms(&m) {
            if tname.starts_with("translate") {
                continue;
            }
            let b = analyze(&t).unwrap();
            check_same(&format!("{name}, {tname}"), &a, &b);
        }
        let (r, new_to_old) = renumber(&m, &mut rng);
        let b = analyze(&r).unwrap();
        assert_eq!(
            map_pairs_back(&b, &new_to_old),
            a.intersecting_pairs,
            "{name}: renumbered"
        );
        assert_eq!(kinds(&a), kinds(&b), "{name}: renumbered kinds");
    }
}

/// Every pair of triangles that share no edge and cross: exact box overlap (a sweep along x),
/// then the public exact test.
fn brute_pairs(m: &Mesh, topo: &Topology) -> Vec<[u32; 2]> {
    let n = m.triangle_count();
    let boxes: Vec<([f64; 3], [f64; 3])> = (0..n)
        .map(|t| {
            let p = m.triangle_points(t);
            let lo = [0, 1, 2].map(|k| p[0][k].min(p[1][k]).min(p[2][k]));
            let hi = [0, 1, 2].map(|k| p[0][k].max(p[1][k]).max(p[2][k]));
            (lo, hi)
        })
        .collect();
    let mut by_x: Vec<usize> = (0..n).collect();
    by_x.sort_by(|&a, &b| boxes[a].0[0].total_cmp(&boxes[b].0[0]));
    let mut pairs = Vec::new();
    for (k, &i) in by_x.iter().enumerate() {
        for &j in &by_x[k + 1..] {
            if boxes[j].0[0] > boxes[i].1[0] {
                break;
            }
            let apart =
                (1..3).any(|a| boxes[j].0[a] > boxes[i].1[a] || boxes[i].0[a] > boxes[j].1[a]);
            if apart || shares_edge(m, i, j) {
                continue;
            }
            let (a, b) = (i.min(j) as u32, i.max(j) as u32);
            if intersect_triangles(m, topo, a, b).is_some() {
                pairs.push([a, b]);
            }
        }
    }
    pairs.sort_unstable();
    pairs
}

/// On sheets of thousands of triangles the analysis finds exactly the crossing pairs of the
/// brute-force reference: on built-in tangled scenes, and frame by frame on one kept analyzer
/// while the whole sheet drifts and a bump of it rises through the flap above it and sinks below
/// (vertices staying in their boxes, leaving them, and pairs asleep that must wake).
#[test]
fn analysis_matches_brute_force_on_large_sheets_and_moving_folds() {
    for (name, size) in [
        ("tangled_sheet", 64),
        ("default", 60),
        ("fold_through_itself", 60),
        ("two_layers_same_grid", 60),
    ] {
        let m = scenes::build(name, Some(size)).unwrap();
        let topo = Topology::build(&m).unwrap();
        let a = analyze(&m).unwrap();
        let want = brute_pairs(&m, &topo);
        assert_eq!(a.intersecting_pairs, want, "{name}");
    }
    let mut m = scenes::build("tangled_sheet", Some(64)).unwrap();
    let topo = Topology::build(&m).unwrap();
    let rest = m.positions.clone();
    let lo = rest
        .iter()
        .fold([f64::INFINITY; 2], |l, p| [l[0].min(p[0]), l[1].min(p[1])]);
    let hi = rest.iter().fold([f64::NEG_INFINITY; 2], |h, p| {
        [h[0].max(p[0]), h[1].max(p[1])]
    });
    let centre = [0.5 * (lo[0] + hi[0]), 0.3 * lo[1] + 0.7 * hi[1]];
    let radius = 0.2 * (hi[0] - lo[0]);
    let mut analyzer = untangle::gia::Analyzer::default();
    let mut counts = BTreeSet::new();
    for frame in 0..24 {
        scenes::drift(&mut m, frame);
        // A bump that rises to more than the flap's height, then sinks as far below.
        let height = 0.2 * (frame as f64 * std::f64::consts::PI / 12.0).sin();
        for (p, r) in m.positions.iter_mut().zip(&rest) {
            let d = ((r[0] - centre[0]).powi(2) + (r[1] - centre[1]).powi(2)).sqrt() / radius;
            if d < 1.0 && r[2].abs() < 1e-9 {
                p[2] = r[2] + height * (1.0 - d * d).powi(2);
            }
        }
        let got = analyzer.run(&m, &topo).unwrap();
        let want = brute_pairs(&m, &topo);
        assert_eq!(got.intersecting_pairs, want, "frame {frame}");
        counts.insert(want.len());
    }
    assert!(
        counts.len() > 5,
        "the bump changes what crosses: {counts:?}"
    );
}
