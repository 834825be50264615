//! Every built-in scene gives exactly the paths it was constructed for: kinds, splits, partners,
//! loop vertices, boundary ends and inside regions.
//!
//! The expected inside regions are computed from the construction with exact predicates, never
//! from the analysis: in the folded scenes the base is the plane `z = 0` exactly, so a flap vertex
//! is on the wrong side iff its `z < 0`, and a base vertex is on the wrong side iff the flap
//! triangle over it passes below it (`orient3d`, the triangle found by exact `orient2d`).

use robust::{orient2d, orient3d, Coord, Coord3D};
use std::collections::BTreeSet;
use untangle::gia::{analyze, Analysis, Path, PathKind, SplitFrom};
use untangle::mesh::{Mesh, Topology};
use untangle::scenes::{build_detailed, Role, Scene};

fn run(name: &str, size: Option<usize>) -> (Scene, Topology, Analysis) {
    let scene = build_detailed(name, size).unwrap();
    let topo = Topology::build(&scene.mesh).unwrap();
    let a =
        analyze(&scene.mesh).unwrap_or_else(|e| panic!("{name} {size:?}: analysis failed: {e}"));
    check_consistent(name, &scene.mesh, &topo, &a);
    (scene, topo, a)
}

/// What must hold of any analysis, whatever the scene.
fn check_consistent(name: &str, mesh: &Mesh, topo: &Topology, a: &Analysis) {
    assert_eq!(a.vertices, mesh.vertex_count(), "{name}");
    assert_eq!(a.triangles, mesh.triangle_count(), "{name}");
    assert_eq!(a.components, topo.component_count, "{name}");
    // intersecting_pairs: sorted, a < b, no duplicates, exactly the segments' pairs.
    let mut pairs: Vec<[u32; 2]> = a.segments.iter().map(|s| s.tris).collect();
    pairs.sort_unstable();
    pairs.dedup();
    assert_eq!(
        a.intersecting_pairs, pairs,
        "{name}: pairs are the segments' pairs"
    );
    for p in &a.intersecting_pairs {
        assert!(p[0] < p[1], "{name}: pair {p:?} not ordered");
        let shared = mesh.triangles[p[0] as usize]
            .iter()
            .filter(|v| mesh.triangles[p[1] as usize].contains(v))
            .count();
        assert!(shared < 2, "{name}: pair {p:?} shares an edge");
    }
    let mut uses = vec![0usize; a.segments.len()];
    for (i, p) in a.paths.iter().enumerate() {
        assert_eq!(p.id, i, "{name}: path ids are indices");
        let q = &a.paths[p.partner];
        assert_eq!(q.partner, i, "{name}: partners are mutual (path {i})");
        // Paths through loop vertices are their own partners; so is a CLOSED path whose chain's
        // copies exchange after one turn (one closed path covering both).
        let self_partnered = p.partner == i;
        assert!(
            !self_partnered
                || matches!(
                    p.kind,
                    PathKind::LL | PathKind::BLI | PathKind::BLB | PathKind::Closed
                ),
            "{name}: path {i} ({:?}) cannot be its own partner",
            p.kind
        );
        if matches!(p.kind, PathKind::LL | PathKind::BLI | PathKind::BLB) {
            assert!(
                self_partnered,
                "{name}: path {i} ({:?}) is its own partner",
                p.kind
            );
        }
        let (closed, ends) = match p.kind {
            PathKind::Closed | PathKind::LL => (true, 0),
            PathKind::BB | PathKind::BLB => (false, 2),
            PathKind::BI | PathKind::BLI => (false, 1),
            PathKind::II => (false, 0),
        };
        assert_eq!(p.closed, closed, "{name}: path {i} ({:?}) closed", p.kind);
        assert_eq!(
            p.boundary_ends, ends,
            "{name}: path {i} ({:?}) boundary ends",
            p.kind
        );
        if p.kind == PathKind::II {
            assert_eq!(q.kind, PathKind::BB, "{name}: an II path's partner is BB");
        }
        let n_seg = if p.closed {
            p.points.len()
        } else {
            p.points.len() - 1
        };
        assert_eq!(
            p.segments.len(),
            n_seg,
            "{name}: path {i} segments vs points"
        );
        assert_eq!(p.segment_tris.len(), n_seg, "{name}: path {i}");
        assert_eq!(p.partner_point.len(), p.points.len(), "{name}: path {i}");
        for (k, &s) in p.segments.iter().enumerate() {
            let seg = &a.segments[s as usize];
            assert!(seg.tris.contains(&p.segment_tris[k]), "{name}: path {i}");
            uses[s as usize] += 1;
        }
        assert!(
            p.inside_vertices.windows(2).all(|w| w[0] < w[1]),
            "{name}: path {i} inside vertices sorted"
        );
        assert!(p
            .inside_vertices
            .iter()
            .all(|&v| (v as usize) < mesh.vertex_count()));
    }
    assert!(
        uses.iter().all(|&u| u == 2),
        "{name}: every segment is on exactly two path copies (uses {:?})",
        uses.iter().filter(|&&u| u != 2).count()
    );
}

fn c3(p: [f64; 3]) -> Coord3D<f64> {
    Coord3D {
        x: p[0],
        y: p[1],
        z: p[2],
    }
}

fn c2(p: [f64; 3]) -> Coord<f64> {
    Coord { x: p[0], y: p[1] }
}

/// Upper vertices pushed below the base (`z < 0`), grouped into connected pieces.
fn pushed_groups(s: &Scene, topo: &Topology) -> Vec<BTreeSet<u32>> {
    let pushed =
        |v: u32| s.roles[v as usize] == Role::Upper && s.mesh.positions[v as usize][2] < 0.0;
    let mut seen = vec![false; s.mesh.vertex_count()];
    let mut groups = Vec::new();
    for v in 0..s.mesh.vertex_count() as u32 {
        if !pushed(v) || seen[v as usize] {
            continue;
        }
        let mut g = BTreeSet::new();
        let mut stack = vec![v];
        seen[v as usize] = true;
        while let Some(x) = stack.pop() {
            g.insert(x);
            for &e in topo.vertex_edges(x) {
                let y = topo.other_vertex(e, x);
                if pushed(y) && !seen[y as usize] {
                    seen[y as usize] = true;
                    stack.push(y);
                }
            }
        }
        groups.push(g);
    }
    groups
}

/// Base vertices over which the flap, near `group`, has passed below the base.
fn base_under(s: &Scene, group: &BTreeSet<u32>) -> BTreeSet<u32> {
    let m = &s.mesh;
    let tris: Vec<usize> = (0..m.triangle_count())
        .filter(|&t| {
            let tri = m.triangles[t];
            tri.iter().all(|&v| s.roles[v as usize] != Role::Lower)
                && tri.iter().any(|v| group.contains(v))
        })
        .collect();
    let mut out = BTreeSet::new();
    for v in 0..m.vertex_count() {
        if s.roles[v] != Role::Lower {
            continue;
        }
        let p = m.positions[v];
        assert_eq!(p[2], 0.0, "the base is flat");
        for &t in &tris {
            let [a, b, c] = m.triangle_points(t);
            let o = [
                orient2d(c2(a), c2(b), c2(p)),
                orient2d(c2(b), c2(c), c2(p)),
                orient2d(c2(c), c2(a), c2(p)),
            ];
            let inside = o.iter().all(|&x| x > 0.0) || o.iter().all(|&x| x < 0.0);
            if !inside {
                continue;
            }
            let here = orient3d(c3(a), c3(b), c3(c), c3(p));
            let high = orient3d(c3(a), c3(b), c3(c), c3([p[0], p[1], 1.0e3]));
            assert!(here != 0.0 && high != 0.0, "generic scene");
            if (here > 0.0) == (high > 0.0) {
                // The base vertex is on the same side of the flap triangle as a point high above
                // it: the flap passes below it.
                out.insert(v as u32);
            }
        }
    }
    out
}

fn inside(p: &Path) -> BTreeSet<u32> {
    p.inside_vertices.iter().copied().collect()
}

fn is_boundary_vertex(topo: &Topology, v: u32) -> bool {
    topo.vertex_edges(v)
        .iter()
        .any(|&e| topo.is_boundary_edge(e))
}

/// The multiset of (kind, split) of the paths.
fn kinds(a: &Analysis) -> Vec<(PathKind, Option<SplitFrom>)> {
    let mut k: Vec<_> = a.paths.iter().map(|p| (p.kind, p.split_from)).collect();
    k.sort_by_key(|(k, s)| (*k, s.map(|s| s.name())));
    k
}

/// Checks a folded scene: every pushed group is a CLOSED pair (flap inside = the group, base
/// inside = the base under it) or, if it reaches the flap's free edge, a BB/II pair (both
/// inside = the group).
fn check_folded(name: &str, size: Option<usize>, split: Option<SplitFrom>) {
    let (s, topo, a) = run(name, size);
    let groups = pushed_groups(&s, &topo);
    assert!(
        !groups.is_empty(),
        "{name}: the construction pushes the flap through"
    );
    let mut expected = Vec::new();
    let mut used = vec![false; a.paths.len()];
    for g in &groups {
        let dip = g.iter().any(|&v| is_boundary_vertex(&topo, v));
        let base = base_under(&s, g);
        assert!(!base.is_empty(), "{name}: a pushed group has base under it");
        let (ka, kb, ia, ib) = if dip {
            (PathKind::BB, PathKind::II, g.clone(), g.clone())
        } else {
            (PathKind::Closed, PathKind::Closed, g.clone(), base)
        };
        expected.push((ka, split));
        expected.push((kb, split));
        let found = a.paths.iter().position(|p| {
            !used[p.id] && p.kind == ka && p.split_from == split && inside(p) == ia && {
                let q = &a.paths[p.partner];
                q.kind == kb && q.split_from == split && inside(q) == ib
            }
        });
        let i = found.unwrap_or_else(|| {
            panic!(
                "{name} {size:?}: no {ka:?}/{kb:?} pair with inside regions of {} and {} vertices; \
                 paths: {:?}",
                ia.len(),
                ib.len(),
                a.paths
                    .iter()
                    .map(|p| (p.kind, p.partner, p.inside_vertices.len()))
                    .collect::<Vec<_>>()
            )
        });
        used[i] = true;
        used[a.paths[i].partner] = true;
    }
    expected.sort_by_key(|(k, s)| (*k, s.map(|s| s.name())));
    assert_eq!(kinds(&a), expected, "{name} {size:?}: exactly these paths");
    // Every intersecting pair is a flap (or fold) triangle against a base triangle.
    for p in &a.intersecting_pairs {
        let on_base = |t: u32| {
            s.mesh.triangles[t as usize]
                .iter()
                .all(|&v| s.mesh.positions[v as usize][2] == 0.0)
        };
        assert!(
            on_base(p[0]) != on_base(p[1]),
            "{name}: pair {p:?} is not flap against base"
        );
    }
}

#[test]
fn folded_flap_through_is_a_closed_pair() {
    for size in [None, Some(16), Some(27)] {
        check_folded("folded_flap_through", size, None);
    }
}

#[test]
fn default_scene_is_a_closed_pair() {
    check_folded("default", None, None);
}

#[test]
fn flap_edge_dip_is_a_bb_ii_pair() {
    for size in [None, Some(16), Some(27)] {
        check_folded("flap_edge_dip", size, None);
    }
}

#[test]
fn tangled_sheet_has_three_closed_pairs_and_two_dips_at_every_size() {
    for size in [36, 126, 224] {
        check_folded("tangled_sheet", Some(size), None);
        let (_, _, a) = run("tangled_sheet", Some(size));
        let k = a.kind_counts();
        assert_eq!(
            (k[0], k[4], k[6]),
            (6, 2, 2),
            "tangled_sheet {size}: 6 CLOSED, 2 BB, 2 II"
        );
    }
}

#[test]
fn crease_eight_is_split_into_a_closed_pair() {
    for size in [None, Some(8), Some(15)] {
        check_folded("crease_eight", size, Some(SplitFrom::Eight));
    }
}

#[test]
fn crease_cross_is_split_into_a_bb_ii_pair() {
    for size in [None, Some(8), Some(15)] {
        check_folded("crease_cross", size, Some(SplitFrom::Cross));
    }
}

#[test]
fn fold_through_itself_is_one_ll_path() {
    for size in [None, Some(10), Some(17)] {
        let (s, topo, a) = run("fold_through_itself", size);
        assert_eq!(a.paths.len(), 1, "one LL path: {:?}", kinds(&a));
        let p = &a.paths[0];
        assert_eq!((p.kind, p.partner, p.split_from), (PathKind::LL, 0, None));
        // Loop vertices: crease vertices with a flap triangle whose other corners lie on
        // opposite sides of the base.
        let m = &s.mesh;
        let z = |v: u32| m.positions[v as usize][2];
        let mut loops = BTreeSet::new();
        for tri in &m.triangles {
            for k in 0..3 {
                let (c, q1, q2) = (tri[k], tri[(k + 1) % 3], tri[(k + 2) % 3]);
                if s.roles[c as usize] == Role::Fold
                    && s.roles[q1 as usize] == Role::Upper
                    && s.roles[q2 as usize] == Role::Upper
                    && (z(q1) < 0.0) != (z(q2) < 0.0)
                {
                    loops.insert(c);
                }
            }
        }
        assert_eq!(loops.len(), 2, "the construction has two loop vertices");
        let got: BTreeSet<u32> = p.loop_vertices.iter().copied().collect();
        assert_eq!(got, loops, "LL loop vertices");
        // Inside: the pushed flap, the crease between the loop vertices, the base under it.
        let groups = pushed_groups(&s, &topo);
        assert_eq!(groups.len(), 1);
        let mut want = groups[0].clone();
        want.extend(base_under(&s, &groups[0]));
        for v in 0..m.vertex_count() as u32 {
            if s.roles[v as usize] == Role::Fold && !loops.contains(&v) {
                let ups: Vec<u32> = topo
                    .vertex_edges(v)
                    .iter()
                    .map(|&e| topo.other_vertex(e, v))
                    .filter(|&w| s.roles[w as usize] == Role::Upper)
                    .collect();
                if ups.iter().all(|&w| z(w) < 0.0) {
                    want.insert(v);
                }
            }
        }
        assert_eq!(inside(p), want, "LL inside region ({size:?})");
    }
}

#[test]
fn slotted_cards_are_a_bi_bi_pair() {
    for size in [None, Some(4), Some(16)] {
        let (_, topo, a) = run("slotted_cards", size);
        assert_eq!(topo.component_count, 2);
        assert_eq!(kinds(&a), vec![(PathKind::BI, None), (PathKind::BI, None)]);
        let comp = |p: &Path| -> BTreeSet<u32> {
            p.segment_tris
                .iter()
                .map(|&t| topo.tri_component[t as usize])
                .collect()
        };
        let (c0, c1) = (comp(&a.paths[0]), comp(&a.paths[1]));
        assert_eq!(c0.len(), 1, "a BI copy lies on one card");
        assert_eq!(c1.len(), 1);
        assert_ne!(c0, c1, "the two copies lie on different cards");
        assert_eq!(a.paths[0].partner, 1);
        assert!(a.paths.iter().all(|p| p.inside_vertices.is_empty()));
        for p in &a.intersecting_pairs {
            assert_ne!(
                topo.tri_component[p[0] as usize],
                topo.tri_component[p[1] as usize]
            );
        }
    }
}

/// `f(x) == y` for an increasing `f` on `[lo, hi]`, by bisection.
fn solve(f: impl Fn(f64) -> f64, y: f64, mut lo: f64, mut hi: f64) -> f64 {
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if f(mid) < y {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

#[test]
fn cone_is_one_bli_path_at_its_apex() {
    use std::f64::consts::TAU;
    // The construction (see engine/src/scenes/cone.rs): wound 400 degrees, slope s, radius factor R,
    // spoke bend g, uv angle 0.8 phi and uv radius r / 2.
    let total = TAU * 400.0 / 360.0;
    let e = total - TAU;
    let slope = |p: f64| {
        if p <= e {
            0.5 - 0.15 * (p - e / 2.0)
        } else if p <= TAU {
            0.5 - 0.15 * e / 2.0
        } else {
            0.5 + 0.15 * (p - TAU - e / 2.0)
        }
    };
    let big_r = |p: f64| 1.0 + 0.15 * p / total;
    let g = |r: f64| r * (1.0 + 0.15 * r);
    // Near the apex (g(r) ~ r) the ends cross where s / R agree; at the first end's rim, where
    // its height equals that of the last end's point over it (at ring parameter rb(psi)).
    let psi0 = solve(
        |p| slope(p + TAU) * big_r(p) - slope(p) * big_r(p + TAU),
        0.0,
        0.0,
        e,
    );
    let rb = |p: f64| solve(g, g(1.0) * big_r(p) / big_r(p + TAU), 0.0, 1.0);
    let psi1 = solve(|p| rb(p) * slope(p + TAU) - slope(p), 0.0, 0.0, e);
    let r1 = rb(psi1);
    assert!(psi0 > 0.1 * e && psi0 < 0.9 * e && psi1 > 0.1 * e && psi1 < 0.9 * e);
    for size in [None, Some(6), Some(13)] {
        let (s, topo, a) = run("cone", size);
        assert_eq!(a.paths.len(), 1, "one BLI path: {:?}", kinds(&a));
        let p = &a.paths[0];
        assert_eq!((p.kind, p.partner, p.split_from), (PathKind::BLI, 0, None));
        assert_eq!(p.loop_vertices, vec![0], "the apex is the loop vertex");
        assert!(
            is_boundary_vertex(&topo, 0),
            "the apex is where the cut edges meet"
        );
        assert_eq!(p.boundary_ends, 1, "the far end is on the first end's rim");
        // The inside region: the disc around the apex (uv radius r1 / 2, the inside end's) cut
        // by the path, on the side of the cut: spokes before the crossing on the first end,
        // after it on the last end. A ring within a fifth of a ring of r1 is ambiguous (the
        // path's inside end is on a triangle of that ring) and not checked.
        let rings = size.unwrap_or(10) - 1;
        let step = total / ((s.mesh.vertex_count() - 1) / rings - 1) as f64;
        let uv = s.mesh.vertex_uvs();
        let mut want = BTreeSet::new();
        let mut ambiguous = BTreeSet::new();
        for (v, q) in uv.iter().enumerate().skip(1) {
            let (du, dv) = (q[0] - 0.5, q[1] - 0.5);
            let r = 2.0 * du.hypot(dv);
            let phi = dv.atan2(du).rem_euclid(TAU) / 0.8;
            for c in [psi0.min(psi1), psi0.max(psi1)] {
                for w in [c, c + TAU] {
                    assert!(
                        (phi - w).abs() > 0.2 * step,
                        "{size:?}: vertex {v} too near the path"
                    );
                }
            }
            let wedge = phi < psi0.min(psi1) || phi > TAU + psi0.max(psi1);
            if (r - r1).abs() < 0.2 / rings as f64 {
                ambiguous.insert(v as u32);
                assert!(
                    wedge || !p.inside_vertices.contains(&(v as u32)),
                    "{size:?}: {v}"
                );
            } else if r < r1 && wedge {
                want.insert(v as u32);
            }
        }
        let got: BTreeSet<u32> = inside(p).difference(&ambiguous).copied().collect();
        assert!(!want.is_empty());
        assert_eq!(got, want, "{size:?}: inside region");
    }
}

#[test]
fn crease_bli_is_one_bli_path_at_a_crease_vertex() {
    for size in [None, Some(10), Some(15)] {
        let (s, topo, a) = run("crease_bli", size);
        assert_eq!(a.paths.len(), 1, "one BLI path: {:?}", kinds(&a));
        let p = &a.paths[0];
        assert_eq!((p.kind, p.partner, p.split_from), (PathKind::BLI, 0, None));
        assert_eq!(p.boundary_ends, 1, "the far end is on B's free edge");
        // The loop vertex: the crease vertex with a flap triangle whose other corners lie on
        // opposite sides of the base (see engine/src/scenes/crease_bli.rs).
        let m = &s.mesh;
        let z = |v: u32| m.positions[v as usize][2];
        let mut loops = BTreeSet::new();
        for tri in &m.triangles {
            for k in 0..3 {
                let (c, q1, q2) = (tri[k], tri[(k + 1) % 3], tri[(k + 2) % 3]);
                if s.roles[c as usize] == Role::Fold
                    && s.roles[q1 as usize] == Role::Upper
                    && s.roles[q2 as usize] == Role::Upper
                    && (z(q1) < 0.0) != (z(q2) < 0.0)
                {
                    loops.insert(c);
                }
            }
        }
        assert_eq!(loops.len(), 1, "the construction has one loop vertex");
        let lv = *loops.first().unwrap();
        assert_eq!(p.loop_vertices, vec![lv], "BLI loop vertex");
        // The path's two ends, from the construction: where B's free edge crosses the base
        // (between its pushed and unpushed vertex), on B and, directly under it, on A (A's uv
        // is its world (x, y) shifted by the crease's v).
        let uv = m.vertex_uvs();
        let free_edge: Vec<u32> = (0..m.vertex_count() as u32)
            .filter(|&v| s.roles[v as usize] == Role::Upper && is_boundary_vertex(&topo, v))
            .collect();
        let crossing = m
            .triangles
            .iter()
            .flat_map(|t| [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])])
            .find(|&(x, y)| {
                free_edge.contains(&x)
                    && free_edge.contains(&y)
                    && topo
                        .vertex_edges(x)
                        .iter()
                        .any(|&e| topo.other_vertex(e, x) == y && topo.is_boundary_edge(e))
                    && (z(x) < 0.0) != (z(y) < 0.0)
            })
            .expect("B's free edge crosses the base once");
        let (x, y) = crossing;
        let t = z(x) / (z(x) - z(y));
        let lerp = |a: [f64; 2], b: [f64; 2]| [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])];
        let end_b = lerp(uv[x as usize], uv[y as usize]);
        let (px, py) = (m.positions[x as usize], m.positions[y as usize]);
        let crease_v = uv[lv as usize][1];
        let end_a = [
            px[0] + t * (py[0] - px[0]),
            crease_v + px[1] + t * (py[1] - px[1]),
        ];
        let d = |q: [f64; 2]| (q[0] - uv[lv as usize][0]).hypot(q[1] - uv[lv as usize][1]);
        let radius = d(end_b).min(d(end_a));
        // Inside: the tucked flap, the crease under it and the base on the tucked side of the
        // path's A copy (the world curve where B crosses the base, a graph x(y) from the loop
        // vertex to the free edge; beyond its end, the disc lies on the tucked side of the end),
        // within the disc.
        let mut curve: Vec<[f64; 2]> = vec![[m.positions[lv as usize][0], 0.0]];
        for t in &m.triangles {
            for (x, y) in [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])] {
                let up = |v: u32| s.roles[v as usize] == Role::Upper;
                if up(x) && up(y) && x < y && (z(x) < 0.0) != (z(y) < 0.0) {
                    let (px, py) = (m.positions[x as usize], m.positions[y as usize]);
                    let t = z(x) / (z(x) - z(y));
                    let q = [px[0] + t * (py[0] - px[0]), px[1] + t * (py[1] - px[1])];
                    if !curve.contains(&q) {
                        curve.push(q);
                    }
                }
            }
        }
        curve.sort_by(|a, b| a[1].total_cmp(&b[1]));
        let x_of = |y: f64| {
            for w in curve.windows(2) {
                if w[0][1] <= y && y <= w[1][1] && w[1][1] > w[0][1] {
                    return w[0][0] + (y - w[0][1]) / (w[1][1] - w[0][1]) * (w[1][0] - w[0][0]);
                }
            }
            curve.last().unwrap()[0]
        };
        let mut side = BTreeSet::new();
        for v in 0..m.vertex_count() as u32 {
            let p = m.positions[v as usize];
            let tucked = match s.roles[v as usize] {
                Role::Upper => p[2] < 0.0,
                Role::Fold => {
                    v != lv
                        && topo
                            .vertex_edges(v)
                            .iter()
                            .map(|&e| topo.other_vertex(e, v))
                            .filter(|&w| s.roles[w as usize] == Role::Upper)
                            .all(|w| z(w) < 0.0)
                }
                Role::Lower => p[0] < x_of(p[1]),
                Role::Other => false,
            };
            if tucked {
                side.insert(v);
            }
        }
        let h = 1.0 / (m.vertex_count() as f64).sqrt();
        let mut want = BTreeSet::new();
        for &v in &side {
            let r = d(uv[v as usize]);
            assert!(
                (r - radius).abs() > 1e-3 * h,
                "vertex {v} too near the disc's rim"
            );
            if r < radius {
                want.insert(v);
            }
        }
        assert!(want.len() >= 10, "{size:?}: {want:?}");
        assert_eq!(inside(p), want, "BLI inside region ({size:?})");
    }
}

#[test]
fn flat_floor_has_no_intersection() {
    for size in [None, Some(2), Some(40)] {
        let (_, _, a) = run("flat_floor", size);
        assert!(a.is_clean(), "coplanar neighbours do not intersect");
        assert!(a.segments.is_empty() && a.paths.is_empty());
    }
}

#[test]
fn two_layers_same_grid_gives_consistent_paths() {
    for size in [None, Some(5), Some(12)] {
        let (_, topo, a) = run("two_layers_same_grid", size);
        // Whatever the tie-breaking rule makes of the exact contacts, the pairs are between the
        // layers (each layer alone is clean) and the paths pass `check_consistent`.
        for p in &a.intersecting_pairs {
            assert_ne!(
                topo.tri_component[p[0] as usize],
                topo.tri_component[p[1] as usize]
            );
        }
    }
}
