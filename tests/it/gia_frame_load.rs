//! Frames given to the analyzer as a simulator sends them (f32 positions, `Analyzer::load`)
//! are analysed exactly as the same positions widened and analysed from scratch, every frame,
//! whatever moved; bad frames are named and lose nothing.

use untangle::gia::Analyzer;
use untangle::mesh::{Mesh, MeshError, Topology};

use crate::common;
use common::without_timings as strip;

/// The positions as a simulator would send them: f32, x, y, z per vertex.
fn wire(m: &Mesh) -> Vec<f32> {
    m.positions
        .iter()
        .flat_map(|p| p.map(|x| x as f32))
        .collect()
}

/// `m` with its positions as the f64 widening of `flat`.
fn widened(m: &Mesh, flat: &[f32]) -> Mesh {
    let mut w = m.clone();
    for (p, q) in w.positions.iter_mut().zip(flat.chunks_exact(3)) {
        *p = [q[0] as f64, q[1] as f64, q[2] as f64];
    }
    w
}

#[test]
fn frames_loaded_as_f32_equal_full_analyses_of_the_same_positions() {
    // The tangled benchmark sheet: every vertex drifts a little every frame, a patch moves fast
    // from frame 10 on, every fifth frame repeats the last one, and from frame 30 to 34 the frames
    // come as f64 (`run` without a load) before f32 frames resume.
    let mut m = untangle::scenes::build("tangled_sheet", Some(36)).unwrap();
    let topo = Topology::build(&m).unwrap();
    let edge = m.mean_edge_length();
    let patch = common::patch_around_middle(&m, 6.0);
    let mut inc = Analyzer::default();
    let mut loaded = Mesh {
        positions: vec![[0.0; 3]; m.vertex_count()],
        ..m.clone()
    };
    let (mut tangled, mut repeats) = (0, 0);
    let mut flat = wire(&m);
    for frame in 0..45 {
        let repeat = frame > 0 && frame % 5 == 0;
        if !repeat {
            untangle::scenes::drift(&mut m, frame);
            if frame >= 10 {
                for &i in &patch {
                    m.positions[i][2] += 0.3 * edge * ((frame as f64) * 0.7).sin();
                }
            }
            flat = wire(&m);
        }
        let expected = widened(&m, &flat);
        let got = if (30..35).contains(&frame) {
            loaded.positions.clone_from(&expected.positions);
            inc.run(&loaded, &topo).unwrap()
        } else if frame == 40 {
            // Another mesh buffer, holding stale positions: it is written in full.
            let mut other = m.clone();
            other.positions.iter_mut().for_each(|p| p[0] += 1.0);
            let f = inc.load(&flat, &mut other, false).unwrap();
            assert_eq!(other.positions, expected.positions, "frame {frame}: loaded");
            let a = inc.run_loaded(f, &other, &topo).unwrap().clone();
            loaded = other;
            a
        } else {
            let f = inc.load(&flat, &mut loaded, frame % 2 == 0).unwrap();
            assert_eq!(
                loaded.positions, expected.positions,
                "frame {frame}: loaded"
            );
            inc.run_loaded(f, &loaded, &topo).unwrap().clone()
        };
        let full = Analyzer::default().run_full(&expected, &topo).unwrap();
        assert_eq!(strip(&got), strip(&full), "frame {frame}");
        if repeat && frame != 30 {
            assert_eq!(inc.moved_triangles(), 0, "frame {frame} repeats the last");
            repeats += 1;
        }
        tangled += usize::from(!got.segments.is_empty());
    }
    assert!(tangled > 40, "the sheet must stay tangled ({tangled})");
    assert!(repeats >= 7);
}

#[test]
fn bad_frames_are_named_and_the_next_good_frame_is_exact() {
    let m = untangle::scenes::build("tangled_sheet", Some(36)).unwrap();
    let topo = Topology::build(&m).unwrap();
    let mut inc = Analyzer::default();
    let mut loaded = m.clone();
    let good = wire(&m);
    let f = inc.load(&good, &mut loaded, false).unwrap();
    inc.run_loaded(f, &loaded, &topo).unwrap();

    // A NaN names its vertex.
    let mut bad = good.clone();
    bad[3 * 7 + 1] = f32::NAN;
    let e = inc.load(&bad, &mut loaded, false).map(drop).unwrap_err();
    assert!(matches!(e, MeshError::NonFinite { index: 7, .. }), "{e:?}");

    // A triangle collapsed by moving one corner onto another is named exactly.
    let [a, b, _] = m.triangles[40];
    let mut collapsed = good.clone();
    for k in 0..3 {
        collapsed[3 * a as usize + k] = collapsed[3 * b as usize + k];
    }
    let first = m
        .triangles
        .iter()
        .position(|t| t.contains(&a) && t.contains(&b))
        .unwrap();
    match inc
        .load(&collapsed, &mut loaded, false)
        .map(drop)
        .unwrap_err()
    {
        MeshError::ZeroArea { triangle, .. } => assert_eq!(triangle, first),
        e => panic!("{e:?}"),
    }

    // A wrong count is named, not a panic.
    let e = inc
        .load(&good[..good.len() - 3], &mut loaded, false)
        .map(drop);
    assert!(matches!(
        e,
        Err(MeshError::PositionCountMismatch { vertices, .. }) if vertices == m.vertex_count()
    ));

    // The next good frame (vertex 7 moved a little) is analysed exactly, compared with the last
    // good frame: only the triangles around vertex 7 are retested.
    let mut next = good.clone();
    next[3 * 7 + 2] += 1e-3;
    let f = inc.load(&next, &mut loaded, false).unwrap();
    // Every vertex the bad frames wrote is written back, not only the one that moved.
    assert_eq!(loaded.positions, widened(&m, &next).positions);
    let got = inc.run_loaded(f, &loaded, &topo).unwrap();
    let full = Analyzer::default()
        .run_full(&widened(&m, &next), &topo)
        .unwrap();
    assert_eq!(strip(got), strip(&full));
    let around_7 = m.triangles.iter().filter(|t| t.contains(&7)).count();
    assert_eq!(inc.moved_triangles(), around_7);
}

#[test]
fn a_fresh_mesh_every_frame_is_loaded_in_full() {
    // A caller that clones its template mesh every frame: the allocator may hand back the last
    // frame's buffer, holding anything; the load must not take it for the last frame.
    let m = untangle::scenes::build("tangled_sheet", Some(36)).unwrap();
    let topo = Topology::build(&m).unwrap();
    let template = Mesh {
        positions: vec![[0.0; 3]; m.vertex_count()],
        ..m.clone()
    };
    let mut inc = Analyzer::default();
    let mut flat = wire(&m);
    for frame in 0..12 {
        // Every 7th vertex moves a little.
        for v in (frame % 7..m.vertex_count()).step_by(7) {
            flat[3 * v + 2] += 1e-4;
        }
        let mut mesh = template.clone();
        let f = inc.load(&flat, &mut mesh, false).unwrap();
        let expected = widened(&m, &flat);
        assert_eq!(mesh.positions, expected.positions, "frame {frame}");
        let got = inc.run_loaded(f, &mesh, &topo).unwrap();
        let full = Analyzer::default().run_full(&expected, &topo).unwrap();
        assert_eq!(strip(got), strip(&full), "frame {frame}");
    }
}

#[test]
fn a_large_frame_loads_the_same_in_parallel_and_names_the_first_bad_vertex() {
    // 40,000 vertices: above the size from which `parallel` splits the pass over the pool.
    let scene = untangle::mock::build_scene("drape", 200).unwrap();
    let m = scene.mesh();
    let topo = Topology::build(&m).unwrap();
    let (mut seq, mut par) = (Analyzer::default(), Analyzer::default());
    let (mut ms, mut mp) = (m.clone(), m.clone());
    let mut flat = wire(&m);
    for frame in 0..3 {
        // Frame 0 has no previous frame; then a few scattered vertices move.
        if frame > 0 {
            for v in (frame * 13..m.vertex_count()).step_by(997) {
                flat[3 * v] += 1e-3;
            }
        }
        let fs = seq.load(&flat, &mut ms, false).unwrap();
        let fp = par.load(&flat, &mut mp, true).unwrap();
        assert_eq!(ms.positions, widened(&m, &flat).positions, "frame {frame}");
        assert_eq!(mp.positions, ms.positions, "frame {frame}");
        let a = seq.run_loaded(fs, &ms, &topo).unwrap();
        let b = par.run_loaded(fp, &mp, &topo).unwrap();
        assert_eq!(strip(a), strip(b), "frame {frame}");
        assert_eq!(
            seq.moved_triangles(),
            par.moved_triangles(),
            "frame {frame}"
        );
    }
    // Offenders in two different chunks: the first one is named.
    let mut bad = flat.clone();
    bad[3 * 39_990 + 1] = f32::NAN;
    bad[3 * 20_000 + 2] = f32::NEG_INFINITY;
    match par.load(&bad, &mut mp, true).map(drop).unwrap_err() {
        MeshError::NonFinite { index, .. } => assert_eq!(index, 20_000),
        e => panic!("{e:?}"),
    }
}

#[test]
fn a_stale_or_misdirected_loaded_frame_is_compared_not_trusted() {
    // A loaded frame used after another load, or with another mesh buffer, does not vouch for
    // the positions: the run compares them itself, and the analysis is still exact.
    let m = untangle::scenes::build("tangled_sheet", Some(36)).unwrap();
    let topo = Topology::build(&m).unwrap();
    let full_of = |mesh: &Mesh| Analyzer::default().run_full(mesh, &topo).unwrap();
    let start = full_of(&m);
    // A vertex on an intersection: moving it changes the segments.
    let v = m.triangles[start.intersecting_pairs[0][0] as usize][0] as usize;
    let mut moved = m.clone();
    moved.positions[v][2] += 0.5 * m.mean_edge_length();
    let mut inc = Analyzer::default();
    let mut held = m.clone();
    let f = inc.load(&wire(&m), &mut held, false).unwrap();
    inc.run_loaded(f, &held, &topo).unwrap();
    // Loaded: the moved frame into `held`, then the unmoved one into another buffer; the first
    // is run.
    let first = inc.load(&wire(&moved), &mut held, false).unwrap();
    let mut other = m.clone();
    let _second = inc.load(&wire(&m), &mut other, false).unwrap();
    let expected = full_of(&widened(&m, &wire(&moved)));
    assert_ne!(strip(&expected), strip(&start), "the move must matter");
    let got = inc.run_loaded(first, &held, &topo).unwrap();
    assert_eq!(strip(got), strip(&expected), "a stale loaded frame");
    // Loaded unmoved into `held`, run on another buffer holding the moved positions.
    let f = inc.load(&wire(&m), &mut held, false).unwrap();
    let copy = widened(&m, &wire(&moved));
    let got = inc.run_loaded(f, &copy, &topo).unwrap();
    assert_eq!(strip(got), strip(&expected), "another buffer");
}
