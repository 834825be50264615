//! Small hand-built tangles checked against their known paths.

use crate::common;

use untangle::gia::{analyze, PathKind};
use untangle::mesh::Mesh;

/// A grid of `n x n` vertices over `[0, size]^2` with height `z(x, y)`, appended to `mesh`.
fn grid(mesh: &mut Mesh, n: usize, size: f64, offset: [f64; 2], z: impl Fn(f64, f64) -> f64) {
    let base = mesh.positions.len() as u32;
    let ubase = mesh.uvs.len() as u32;
    for j in 0..n {
        for i in 0..n {
            let (u, v) = (i as f64 / (n - 1) as f64, j as f64 / (n - 1) as f64);
            let (x, y) = (offset[0] + u * size, offset[1] + v * size);
            mesh.positions.push([x, y, z(x, y)]);
            mesh.uvs.push([u, v]);
        }
    }
    for j in 0..n - 1 {
        for i in 0..n - 1 {
            let a = (j * n + i) as u32;
            let (b, c, d) = (a + 1, a + n as u32, a + n as u32 + 1);
            for t in [[a, b, d], [a, d, c]] {
                mesh.triangles.push([base + t[0], base + t[1], base + t[2]]);
                mesh.tri_uvs
                    .push([ubase + t[0], ubase + t[1], ubase + t[2]]);
            }
        }
    }
}

#[test]
fn bump_through_a_flat_sheet_is_a_closed_pair() {
    let mut m = Mesh::default();
    grid(&mut m, 21, 4.0, [0.0, 0.0], |_, _| 0.0);
    grid(&mut m, 21, 4.0, [0.05, 0.03], |x, y| {
        let r2 = (x - 2.0).powi(2) + (y - 2.0).powi(2);
        0.3 - 0.6 * (-r2).exp()
    });
    let a = analyze(&m).unwrap();
    let kinds: Vec<_> = a.paths.iter().map(|p| p.kind).collect();
    assert_eq!(
        kinds,
        vec![PathKind::Closed, PathKind::Closed],
        "{:#?}",
        a.paths.len()
    );
    assert_eq!(a.paths[0].partner, 1);
    assert_eq!(a.paths[1].partner, 0);
    for p in &a.paths {
        assert!(!p.inside_vertices.is_empty());
        assert!(p.inside_vertices.len() < 100, "{}", p.inside_vertices.len());
    }
}

#[test]
fn flat_floor_neighbours_never_intersect() {
    let mut m = Mesh::default();
    grid(&mut m, 30, 1.0, [0.0, 0.0], |_, _| 0.0);
    let a = analyze(&m).unwrap();
    assert!(a.intersecting_pairs.is_empty());
    assert!(a.paths.is_empty());
}

#[test]
fn two_layers_on_the_same_grid_cross_consistently() {
    // A flat layer and a layer on the same grid whose heights are exactly zero along a grid
    // line: edges meet edges exactly; the perturbation must still give closed-up paths.
    let mut m = Mesh::default();
    grid(&mut m, 11, 1.0, [0.0, 0.0], |_, _| 0.0);
    grid(&mut m, 11, 1.0, [0.0, 0.0], |x, _| (x - 0.5) * 0.25);
    let a = analyze(&m).expect("paths assemble");
    assert!(!a.paths.is_empty());
    for p in &a.paths {
        assert!(
            matches!(p.kind, PathKind::BB | PathKind::II | PathKind::BI),
            "{:?}",
            p.kind
        );
    }
}

/// A disc around an apex vertex wound 450 degrees into a cone whose second lap crosses the first
/// along a ray from the apex to the rim.
fn overwound_cone(rings: usize, spokes: usize) -> Mesh {
    let mut m = Mesh::default();
    let total = 450.0f64;
    let c = 0.004;
    let slope = |th: f64| {
        if th <= 90.0 {
            0.5 - c * (th - 45.0)
        } else if th <= 360.0 {
            0.5 - 45.0 * c
        } else {
            0.5 + c * (th - 405.0)
        }
    };
    m.positions.push([0.0, 0.0, 0.0]);
    m.uvs.push([0.5, 0.5]);
    for k in 1..=rings {
        let r = k as f64 / rings as f64;
        for i in 0..=spokes {
            let th = i as f64 * total / spokes as f64;
            let rad = th.to_radians();
            m.positions
                .push([r * rad.cos(), r * rad.sin(), r * slope(th)]);
            let ur = (th * 0.75).to_radians();
            m.uvs
                .push([0.5 + 0.5 * r * ur.cos(), 0.5 + 0.5 * r * ur.sin()]);
        }
    }
    let idx = |k: usize, i: usize| (1 + (k - 1) * (spokes + 1) + i) as u32;
    for i in 0..spokes {
        m.triangles.push([0, idx(1, i), idx(1, i + 1)]);
    }
    for k in 1..rings {
        for i in 0..spokes {
            let (a, b, cc, d) = (idx(k, i), idx(k, i + 1), idx(k + 1, i), idx(k + 1, i + 1));
            m.triangles.push([a, cc, d]);
            m.triangles.push([a, d, b]);
        }
    }
    m.tri_uvs = m.triangles.clone();
    m
}

#[test]
fn overwound_cone_is_one_bli_path_at_its_apex() {
    let m = overwound_cone(8, 37);
    let a = analyze(&m).unwrap();
    let kinds: Vec<_> = a.paths.iter().map(|p| p.kind).collect();
    assert_eq!(kinds, vec![PathKind::BLI]);
    let p = &a.paths[0];
    assert_eq!(p.partner, 0);
    assert_eq!(p.loop_vertices, vec![0]);
    assert_eq!(p.boundary_ends, 1);
    assert!(!p.inside_vertices.is_empty(), "BLI disc region is empty");
}

#[test]
fn incremental_runs_equal_full_runs_on_a_moving_tangle() {
    use untangle::gia::Analyzer;
    use untangle::mesh::Topology;
    let strip = common::without_timings;
    let mut m = Mesh::default();
    grid(&mut m, 21, 4.0, [0.0, 0.0], |_, _| 0.0);
    let first_moving = m.positions.len();
    grid(&mut m, 21, 4.0, [0.05, 0.03], |_, _| 0.0);
    let topo = Topology::build(&m).unwrap();
    let mut inc = Analyzer::default();
    let mut seen_kinds = 0;
    for frame in 0..12 {
        // The bump wanders over the sheet and deepens; the flat sheet stays put.
        let (cx, cy) = (1.2 + 0.15 * frame as f64, 2.0 + 0.1 * (frame as f64).sin());
        let depth = 0.1 * frame as f64;
        for v in first_moving..m.positions.len() {
            let [x, y, _] = m.positions[v];
            let r2 = (x - cx).powi(2) + (y - cy).powi(2);
            m.positions[v][2] = 0.3 - depth * (-2.0 * r2).exp();
        }
        let a = inc.run(&m, &topo).unwrap();
        let full = Analyzer::default().run_full(&m, &topo).unwrap();
        assert_eq!(strip(&a), strip(&full), "frame {frame}");
        seen_kinds += a.paths.len();
        // (Half the vertices move every frame, so the analyzer may take frames as full ones.)
    }
    assert!(seen_kinds > 0, "the bump must cut through at some frame");
}

#[test]
fn incremental_runs_equal_full_runs_when_one_tangle_moves_and_the_others_stay() {
    use untangle::gia::Analyzer;
    use untangle::mesh::Topology;
    let strip = common::without_timings;
    // The benchmark sheet: a patch around the middle of the flap breathes up and down (and
    // deepens), the rest of the sheet and its tangles stay put.
    let mut m = untangle::scenes::build("tangled_sheet", Some(36)).unwrap();
    let topo = Topology::build(&m).unwrap();
    let upper: Vec<usize> = (0..m.vertex_count())
        .filter(|&i| m.positions[i][2] > 0.0)
        .collect();
    let c = m.positions[upper[upper.len() / 2]];
    let patch: Vec<usize> = upper
        .iter()
        .copied()
        .filter(|&i| {
            let p = m.positions[i];
            (p[0] - c[0]).powi(2) + (p[1] - c[1]).powi(2) < 0.04
        })
        .collect();
    assert!(!patch.is_empty());
    let mut inc = Analyzer::default();
    let (mut reused, mut regions) = (0, 0);
    for frame in 0..10 {
        let dz = if frame % 2 == 0 { 0.002 } else { -0.001 } * frame as f64;
        for &i in &patch {
            m.positions[i][2] += dz;
        }
        let a = inc.run(&m, &topo).unwrap();
        let full = Analyzer::default().run_full(&m, &topo).unwrap();
        assert_eq!(strip(&a), strip(&full), "frame {frame}");
        if frame > 0 {
            reused += inc.reused_regions();
            assert!(
                inc.moved_triangles() < m.triangle_count() / 4,
                "frame {frame}"
            );
        }
        regions += a
            .paths
            .iter()
            .filter(|p| !p.inside_vertices.is_empty())
            .count();
    }
    assert!(regions > 0, "the sheet must have inside regions");
    assert!(
        reused > 0,
        "the tangles away from the patch keep their regions"
    );
}

#[test]
fn incremental_runs_equal_full_runs_when_every_vertex_moves() {
    use untangle::gia::Analyzer;
    use untangle::mesh::Topology;
    let strip = common::without_timings;
    // Every vertex drifts a little every frame (vertices leave their boxes at different frames);
    // from frame 10 on, a patch also moves fast, so it gets new boxes every frame while the rest
    // of the sheet keeps its own.
    let mut m = untangle::scenes::build("tangled_sheet", Some(36)).unwrap();
    let topo = Topology::build(&m).unwrap();
    let edge = m.mean_edge_length();
    let patch = common::patch_around_middle(&m, 6.0);
    assert!(!patch.is_empty() && patch.len() < m.vertex_count() / 10);
    let mut inc = Analyzer::default();
    let mut tangled = 0;
    for frame in 0..40 {
        untangle::scenes::drift(&mut m, frame);
        if frame >= 10 {
            for &i in &patch {
                m.positions[i][2] += 0.3 * edge * ((frame as f64) * 0.7).sin();
            }
        }
        let a = inc.run(&m, &topo).unwrap();
        let full = Analyzer::default().run_full(&m, &topo).unwrap();
        assert_eq!(strip(&a), strip(&full), "frame {frame}");
        tangled += usize::from(!a.segments.is_empty());
    }
    assert!(tangled > 30, "the sheet must stay tangled ({tangled})");
}

#[test]
fn a_reset_analyzer_serves_a_new_topology_with_the_same_counts() {
    use untangle::gia::Analyzer;
    use untangle::mesh::Topology;
    let strip = common::without_timings;
    let a = untangle::scenes::build("tangled_sheet", Some(36)).unwrap();
    // The same cloth with its vertices renumbered (reversed): same counts, another topology.
    let n = a.vertex_count() as u32;
    let mut b = a.clone();
    b.positions.reverse();
    for t in &mut b.triangles {
        *t = t.map(|v| n - 1 - v);
    }
    // (Corners keep their uvs: triangle t still has the same corners, renamed.)
    let mut inc = Analyzer::default();
    for mut m in [a, b] {
        let topo = Topology::build(&m).unwrap();
        inc.reset();
        for frame in 0..4 {
            untangle::scenes::drift(&mut m, frame);
            let got = inc.run(&m, &topo).unwrap();
            let full = Analyzer::default().run_full(&m, &topo).unwrap();
            assert_eq!(strip(&got), strip(&full), "frame {frame}");
            assert!(!got.segments.is_empty());
        }
    }
}

/// A fan of seven triangles around vertex 1 (from a collapsed garment), one of them (triangle 6)
/// turned the other way round, with triangle 7 across the rim edge of triangle 0. The fan's
/// sectors are all counter-clockwise and wind once around the vertex in projection, yet
/// triangles 0 and 4 cross from the vertex to where triangle 7's edge passes through triangle 4:
/// the fan is not flat, and that crossing continues the one of triangles 4 and 7.
#[test]
fn a_fan_with_a_triangle_turned_round_is_tested_pair_by_pair() {
    let (mesh, _) = untangle::io::load_mesh(common::fixture("flipped_fan.obj")).unwrap();
    let a = analyze(&mesh).expect("the analysis chains every segment");
    for pair in [[0, 4], [4, 7]] {
        assert!(
            a.intersecting_pairs.contains(&pair),
            "{pair:?} in {:?}",
            a.intersecting_pairs
        );
    }
    assert!(!a.paths.is_empty());
}
