//! `resolve` on every built-in scene (every path kind): afterwards the analysis finds no
//! intersecting pair, the topology and uvs are unchanged, the cloth keeps its edge lengths and
//! stays where it was, and cloth far from the intersections does not move.

use untangle::gia::analyze;
use untangle::mesh::{Mesh, Topology};
use untangle::resolve::{resolve, Mode, ResolveOptions};

fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

fn diagonal(m: &Mesh) -> f64 {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in &m.positions {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    dist(lo, hi)
}

/// Vertices at least `rings` edge rings away from every vertex of an intersecting triangle.
fn far_vertices(mesh: &Mesh, topo: &Topology, pairs: &[[u32; 2]], rings: usize) -> Vec<u32> {
    let mut d = vec![usize::MAX; mesh.vertex_count()];
    let mut ring: Vec<u32> = vec![];
    for p in pairs {
        for &t in p {
            for v in mesh.triangles[t as usize] {
                if d[v as usize] != 0 {
                    d[v as usize] = 0;
                    ring.push(v);
                }
            }
        }
    }
    for r in 1..=rings {
        let mut next = vec![];
        for &v in &ring {
            for &e in topo.vertex_edges(v) {
                let w = topo.other_vertex(e, v);
                if d[w as usize] == usize::MAX {
                    d[w as usize] = r;
                    next.push(w);
                }
            }
        }
        ring = next;
    }
    (0..mesh.vertex_count() as u32)
        .filter(|&v| d[v as usize] == usize::MAX)
        .collect()
}

/// Resolves every scene in `mode` and checks the bounds on each, with no exception:
/// intersection-free, same topology and uvs, RMS edge-length change and RMS displacement at
/// most 5% (of the rest length, of the bounding-box diagonal; for loose pieces, measured from
/// each piece's mean move), cloth far from the intersections still. Returns how many paths of
/// each kind the inputs had.
fn resolve_every_scene(mode: Mode) -> [usize; 7] {
    assert!(
        !untangle::scenes::NAMES.is_empty(),
        "no built-in scenes (the scenes module is not merged yet)"
    );
    let mut kinds_seen = [0usize; 7];
    for &name in untangle::scenes::NAMES {
        let mesh = untangle::scenes::build(name, None).unwrap();
        let topo = Topology::build(&mesh).unwrap();
        let before = analyze(&mesh).unwrap();
        for (k, c) in before.kind_counts().iter().enumerate() {
            kinds_seen[k] += c;
        }
        let opts = ResolveOptions {
            max_iters: 100,
            mode,
            ..Default::default()
        };
        let out = resolve(&mesh, &opts, |_| {}).unwrap();
        let s = &out.summary;
        assert!(s.clean, "{name} ({mode:?}): not resolved: {s:?}");
        assert!(analyze(&out.mesh).unwrap().is_clean(), "{name} ({mode:?})");
        assert_eq!(out.mesh.triangles, mesh.triangles, "{name}");
        assert_eq!(out.mesh.uvs, mesh.uvs, "{name}");
        assert_eq!(out.mesh.tri_uvs, mesh.tri_uvs, "{name}");
        assert!(s.rms_edge_change <= 0.05, "{name} ({mode:?}): {s:?}");
        // Cloth six or more edge rings away from every intersecting triangle stays within 2% of
        // the diagonal (within 0.1% on the larger scenes). The slotted cards are two loose
        // pieces, which the resolve moves apart as wholes (`loose_piece_share`): no less than
        // the slot is deep can take them apart, so there each piece's mean move is at most the
        // slot's depth, and the displacement and the far cloth's move are measured from it.
        let diag = diagonal(&mesh);
        let piece_of = |v: u32| topo.tri_component[topo.vertex_tris(v)[0] as usize] as usize;
        let mut piece_move = vec![[0.0f64; 3]; topo.component_count];
        if name == "slotted_cards" {
            let mut count = vec![0usize; topo.component_count];
            for (v, (p, q)) in mesh.positions.iter().zip(&out.mesh.positions).enumerate() {
                let c = piece_of(v as u32);
                for k in 0..3 {
                    piece_move[c][k] += q[k] - p[k];
                }
                count[c] += 1;
            }
            for (m, n) in piece_move.iter_mut().zip(&count) {
                *m = m.map(|x| x / (*n).max(1) as f64);
                // (The cards are a unit high.)
                assert!(
                    dist(*m, [0.0; 3]) <= untangle::scenes::SLOT_DEPTH,
                    "{name} ({mode:?}): a piece moved {m:?}, more than the slot is deep"
                );
            }
        }
        let mut sq = 0.0;
        for (v, (p, q)) in mesh.positions.iter().zip(&out.mesh.positions).enumerate() {
            let moved = [0, 1, 2].map(|k| p[k] + piece_move[piece_of(v as u32)][k]);
            sq += dist(moved, *q).powi(2);
        }
        let rms = (sq / mesh.vertex_count() as f64).sqrt();
        assert!(
            rms <= 0.05 * diag,
            "{name} ({mode:?}): RMS displacement {:.1}% of the diagonal",
            100.0 * rms / diag
        );
        for v in far_vertices(&mesh, &topo, &before.intersecting_pairs, 6) {
            let p = mesh.positions[v as usize];
            let moved = [0, 1, 2].map(|k| p[k] + piece_move[piece_of(v)][k]);
            let d = dist(moved, out.mesh.positions[v as usize]);
            assert!(
                d <= 0.02 * diag,
                "{name} ({mode:?}): far vertex {v} moved {d}"
            );
        }
        // No vertex left exactly on another one (a contact the exact analysis calls touching
        // but a tolerance-based checker such as MeshLab counts as an intersection).
        let mut at = std::collections::HashSet::new();
        for p in out.mesh.positions.iter().filter(|_| !before.is_clean()) {
            assert!(
                at.insert(p.map(|c| (c + 0.0).to_bits())),
                "{name} ({mode:?}): two vertices at {p:?}"
            );
        }
    }
    kinds_seen
}

/// Every kind the scenes produce (BLB needs a degenerate contact).
fn check_every_kind(kinds_seen: [usize; 7]) {
    for (k, &n) in kinds_seen.iter().enumerate() {
        let kind = untangle::gia::PathKind::ALL[k];
        if kind != untangle::gia::PathKind::BLB {
            assert!(n > 0, "no scene has a {} path", kind.name());
        }
    }
}

#[test]
fn every_scene_is_resolved_in_force_mode() {
    check_every_kind(resolve_every_scene(Mode::Forces));
}

/// The paper's direct displacement (inside vertices a bit more than half-way to their
/// targets), under the same bounds.
#[test]
fn every_scene_is_resolved_in_displace_mode() {
    check_every_kind(resolve_every_scene(Mode::Displace));
}
