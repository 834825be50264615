//! Real garments (CLO exports from facebookresearch/DiffAvatar, see tests/fixtures/garments) and
//! the seams they are sewn with: edges with three or more triangles are analysed, not refused.

use crate::common;

use common::fixture;
use std::process::Command;
use untangle::gia::{analyze, PathKind};
use untangle::io::{read_mesh, read_obj};
use untangle::mesh::{Mesh, Topology};
use untangle::resolve::{resolve, ResolveOptions};

fn garment(name: &str) -> Mesh {
    read_mesh(fixture(&format!("garments/{name}"))).unwrap()
}

#[test]
fn the_polo_with_its_sewn_placket_is_read_and_found_clean() {
    let m = garment("polo.obj");
    assert_eq!((m.vertex_count(), m.triangle_count()), (3314, 6508));
    let topo = Topology::build(&m).unwrap();
    let sheets = topo
        .sheets
        .as_ref()
        .expect("the placket's seam is cut open");
    assert_eq!(sheets.seam_edges, 11);
    assert_eq!(topo.component_count, 1, "sewn sheets are one garment");
    let a = analyze(&m).unwrap();
    assert!(a.is_clean(), "{} pairs", a.intersecting_pairs.len());
    assert_eq!(a.vertices, 3314);
}

#[test]
fn three_triangles_on_an_edge_are_read() {
    let m = read_mesh(fixture("non_manifold.obj")).unwrap();
    let topo = Topology::build(&m).unwrap();
    assert_eq!(topo.sheets.as_ref().map(|s| s.seam_edges), Some(1));
    assert!(analyze(&m).unwrap().is_clean());
}

/// A panel of four triangles in z = 0 (x in 0..2, y in 0..2) with a flap sewn on its middle
/// edge x = 1 and standing up in the plane x = 1; `extra` adds more OBJ lines.
fn panel_with_flap(flap_top: [f64; 3], extra: &str) -> Mesh {
    let obj = format!(
        "v 0 0 0\nv 1 0 0\nv 1 2 0\nv 0 2 0\nv 2 0 0\nv 2 2 0\nv {} {} {}\n\
         vt 0 0\nvt 0.5 0\nvt 0.5 1\nvt 0 1\nvt 1 0\nvt 1 1\n\
         vt 2 0\nvt 2 1\nvt 2.5 0.5\n\
         f 1/1 2/2 3/3\nf 1/1 3/3 4/4\nf 2/2 5/5 6/6\nf 2/2 6/6 3/3\n\
         f 2/7 3/8 7/9\n{extra}",
        flap_top[0], flap_top[1], flap_top[2]
    );
    read_obj(obj.as_bytes(), "panel.obj").unwrap()
}

#[test]
fn a_flap_folded_flat_onto_its_panel_does_not_intersect_it() {
    // The flap lies exactly on the panel's right half: it shares the seam edge with the two
    // panel triangles at it, and copies of a vertex are one vertex to the intersection test.
    for top in [
        [2.0, 1.0, 0.0],
        [0.0, 1.0, 0.0],
        [1.0, 1.0, 1.0],
        [1.5, 1.0, 1e-12],
    ] {
        let m = panel_with_flap(top, "");
        let a = analyze(&m).unwrap();
        assert!(a.is_clean(), "flap top {top:?}: {:?}", a.intersecting_pairs);
    }
}

#[test]
fn a_path_across_a_seam_is_one_path_on_the_panel() {
    // A sheet in the plane y = 1 cuts the panel across the seam and the flap up from it.
    let sheet = "v -0.5 1 -0.5\nv 2.5 1 -0.5\nv 2.5 1 0.5\nv -0.5 1 0.5\n\
                 vt 5 0\nvt 6 0\nvt 6 1\nvt 5 1\n\
                 f 8/10 9/11 10/12\nf 8/10 10/12 11/13\n";
    let m = panel_with_flap([1.0, 1.0, 1.0], sheet);
    let a = analyze(&m).unwrap();
    let panel = |t: u32| t < 4;
    let on_panel: Vec<_> = a
        .paths
        .iter()
        .filter(|p| p.segment_tris.iter().all(|&t| panel(t)))
        .collect();
    assert_eq!(on_panel.len(), 1, "{:#?}", a.paths);
    let p = on_panel[0];
    // It runs through both halves of the panel, from one side of the panel to the other.
    assert!(p.segment_tris.iter().any(|&t| t < 2) && p.segment_tris.iter().any(|&t| t >= 2));
    assert_eq!((p.kind, p.boundary_ends), (PathKind::BB, 2));
    // The flap's own path starts at the seam, which is the flap's boundary.
    let on_flap: Vec<_> = a
        .paths
        .iter()
        .filter(|p| p.segment_tris.iter().all(|&t| t == 4))
        .collect();
    assert_eq!(on_flap.len(), 1, "{:#?}", a.paths);
    assert!(on_flap[0].boundary_ends >= 1);
    // Results name the input's vertices only.
    assert!(a.paths.iter().all(|p| p
        .inside_vertices
        .iter()
        .chain(&p.loop_vertices)
        .all(|&v| (v as usize) < m.vertex_count())));
}

#[test]
fn tangled_polos_resolve_clean_and_keep_their_shape() {
    for (name, most_edge_change) in [
        ("polo_front_through_back.obj", 0.02),
        ("polo_placket_through_back.obj", 0.10),
    ] {
        let m = garment(name);
        let before = analyze(&m).unwrap();
        assert!(before.intersecting_pairs.len() > 40, "{name}");
        let out = resolve(&m, &ResolveOptions::default(), |_| {}).unwrap();
        let s = &out.summary;
        assert!(s.clean, "{name}: {} pairs left", s.final_pairs);
        assert!(
            s.rms_edge_change <= most_edge_change,
            "{name}: {:.2}% edge change",
            100.0 * s.rms_edge_change
        );
        assert!(analyze(&out.mesh).unwrap().is_clean());
    }
}

#[test]
fn resolve_checks_its_output_before_the_work() {
    let out = Command::new(env!("CARGO_BIN_EXE_untangle"))
        .args([
            "resolve",
            fixture("garments/polo_front_through_back.obj")
                .to_str()
                .unwrap(),
            "-o",
            "/nonexistent/dir/x.obj",
            "--json",
        ])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(
        out.stdout.is_empty(),
        "no iteration ran: {}",
        String::from_utf8_lossy(&out.stdout)
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("cannot write /nonexistent/dir/x.obj"), "{err}");
}

#[test]
fn resolve_writes_the_garment_back_as_it_was_exported() {
    let input = fixture("garments/polo_front_through_back.obj");
    let dir = std::env::temp_dir().join(format!("untangle-garments-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let output = dir.join("polo.obj");
    let out = Command::new(env!("CARGO_BIN_EXE_untangle"))
        .args(["resolve", input.to_str().unwrap(), "-o"])
        .arg(&output)
        .output()
        .unwrap();
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let before = std::fs::read_to_string(&input).unwrap();
    let after = std::fs::read_to_string(&output).unwrap();
    let count = |s: &str, k: &str| {
        s.lines()
            .filter(|l| l.split_whitespace().next() == Some(k))
            .count()
    };
    for k in ["mtllib", "usemtl", "s", "v", "vt", "f"] {
        assert_eq!(count(&before, k), count(&after, k), "`{k}` lines");
    }
    assert!(count(&before, "vn") > 0);
    assert_eq!(count(&after, "vn"), 0, "normals are dropped");
    let (a, b) = (read_mesh(&input).unwrap(), read_mesh(&output).unwrap());
    assert_eq!(
        (&a.triangles, &a.tri_uvs, &a.uvs),
        (&b.triangles, &b.tri_uvs, &b.uvs)
    );
    assert_ne!(a.positions, b.positions);
    assert!(analyze(&b).unwrap().is_clean());
}

#[test]
fn resolve_says_why_when_the_correction_moves_nothing() {
    let m = garment("polo_front_through_back.obj");
    let mut opts = ResolveOptions::default();
    opts.settings.force_step = 0.0;
    opts.settings.min_step = 0.0;
    let out = resolve(&m, &opts, |_| {}).unwrap();
    let s = &out.summary;
    assert!(!s.clean);
    assert!(s.iterations < 10, "{} iterations", s.iterations);
    let why = s.stopped.as_deref().unwrap_or("");
    assert!(why.contains("moved no vertex"), "{why:?}");
    // The mesh returned is no worse than the input.
    assert!(s.final_pairs <= s.initial_pairs);
}

#[test]
fn resolve_never_returns_a_garment_worse_than_it_was_given() {
    use untangle::resolve::Mode;
    for mode in [Mode::Forces, Mode::Displace] {
        for name in [
            "polo_front_through_back.obj",
            "polo_placket_through_back.obj",
        ] {
            let m = garment(name);
            let opts = ResolveOptions {
                mode,
                ..ResolveOptions::default()
            };
            let out = resolve(&m, &opts, |_| {}).unwrap();
            let s = &out.summary;
            assert!(s.final_pairs <= s.initial_pairs, "{name} {mode:?}");
            assert_eq!(
                analyze(&out.mesh).unwrap().intersecting_pairs.len(),
                s.final_pairs,
                "{name} {mode:?}: the summary counts the mesh returned"
            );
            // Clean, or it says why it stopped before its iterations ran out.
            assert!(
                s.clean || s.stopped.is_some() || s.iterations == opts.max_iters,
                "{name} {mode:?}"
            );
        }
    }
}

#[test]
fn analyze_names_the_files_faces_and_seams() {
    let dir = std::env::temp_dir().join(format!("untangle-garments-faces-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // Two quads (faces 1 and 2), the second standing through the first.
    let path = dir.join("quads.obj");
    std::fs::write(
        &path,
        "mtllib m.mtl\no a\nv 0 0 0\nv 2 0 0\nv 2 2 0\nv 0 2 0\n\
         v 0.5 1 -1\nv 1.5 1 -1\nv 1.5 1 1\nv 0.5 1 1\n\
         vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvn 0 0 1\nusemtl c\ns 1\n\
         f 1/1/1 2/2/1 3/3/1 4/4/1\nf 5/1/1 6/2/1 7/3/1 8/4/1\n",
    )
    .unwrap();
    let run = |p: &std::path::Path, json: bool| {
        let mut c = Command::new(env!("CARGO_BIN_EXE_untangle"));
        c.arg("analyze").arg(p);
        if json {
            c.arg("--json");
        }
        let out = c.output().unwrap();
        assert_eq!(out.status.code(), Some(0));
        String::from_utf8(out.stdout).unwrap()
    };
    let report: serde_json::Value = serde_json::from_str(&run(&path, true)).unwrap();
    assert_eq!(report["triangles"], 4);
    assert_eq!(report["intersecting_faces"], serde_json::json!([[1, 2]]));
    assert_eq!(report["seam_edges"], 0);
    let polo = fixture("garments/polo.obj");
    let report: serde_json::Value = serde_json::from_str(&run(&polo, true)).unwrap();
    assert_eq!(report["seam_edges"], 11);
    assert!(run(&polo, false).contains("11 seam edge(s) with three or more triangles"));
}

#[test]
fn fans_meeting_at_a_vertex_are_cut_apart_and_stay_one_piece() {
    // Two fans of two triangles each meet only at vertex 1 (a bow-tie).
    let obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 -1 0\nv 2 1 0\nv 2 -1 0\n\
               vt 0 0\nvt 1 0\nvt 0 1\nvt 0 -1\nvt 2 1\nvt 2 -1\n\
               f 1/1 2/2 3/3\nf 1/1 4/4 2/2\nf 2/2 5/5 6/6\n";
    let m = read_obj(obj.as_bytes(), "bowtie.obj").unwrap();
    let topo = Topology::build(&m).unwrap();
    let sheets = topo.sheets.as_ref().expect("the shared vertex is cut");
    assert_eq!(sheets.seam_edges, 0);
    assert_eq!(sheets.input_vertex.len(), m.vertex_count() + 1);
    assert_eq!(sheets.input_vertex[m.vertex_count()], 1);
    assert_eq!(topo.component_count, 1);
    let a = analyze(&m).unwrap();
    assert!(a.is_clean());
    assert_eq!((a.vertices, a.components), (6, 1));
}

/// The T-shirt fallen flat through itself (`tshirt_collapsed.obj`, made by
/// `scripts/garment_collapse.py`, see tests/fixtures/garments/README.md): more than half its
/// faces intersecting, hundreds of paths. The layer flip resolves it clean at a small edge
/// change; its time is measured in docs/resolve.md, not here.
#[test]
fn a_tshirt_fallen_flat_through_itself_resolves_clean() {
    let m = garment("tshirt_collapsed.obj");
    let before = analyze(&m).unwrap();
    let faces: std::collections::BTreeSet<u32> = before
        .intersecting_pairs
        .iter()
        .flatten()
        .copied()
        .collect();
    assert!(
        2 * faces.len() > m.triangle_count(),
        "{} of {} faces intersect",
        faces.len(),
        m.triangle_count()
    );
    assert!(before.paths.len() >= 200, "{} paths", before.paths.len());
    let mut iterations = 0;
    let out = resolve(&m, &ResolveOptions::default(), |_| iterations += 1).unwrap();
    let s = &out.summary;
    assert!(s.clean, "{} pairs left: {:?}", s.final_pairs, s.left);
    assert!(s.left.is_none());
    assert!(
        s.rms_edge_change <= 0.05,
        "{:.2}% edge change",
        100.0 * s.rms_edge_change
    );
    assert!(analyze(&out.mesh).unwrap().is_clean());
    assert_eq!(out.mesh.triangles, m.triangles);
    assert_eq!(iterations, s.iterations);
}

/// The polo fallen flat through itself (`polo_collapsed.obj`, sewn placket included) resolves
/// clean with the default settings: it takes more than a hundred iterations, and the iterations
/// go on while they make progress.
#[test]
fn a_collapsed_polo_resolves_clean_with_the_defaults() {
    let m = garment("polo_collapsed.obj");
    let out = resolve(&m, &ResolveOptions::default(), |_| {}).unwrap();
    let s = &out.summary;
    assert!(
        s.clean,
        "{} pairs left: {:?} {:?}",
        s.final_pairs, s.stopped, s.left
    );
    assert!(s.iterations > 100, "{} iterations", s.iterations);
    assert!(
        s.rms_edge_change <= 0.05,
        "{:.2}% edge change",
        100.0 * s.rms_edge_change
    );
    assert!(analyze(&out.mesh).unwrap().is_clean());
}

/// A collapse resolve cannot finish (`tshirt_collapsed_deep.obj`: layers a large part of an
/// edge apart) stops by itself once it makes no progress, long before the iteration cap, and
/// returns the best mesh it saw, saying why it stopped and which paths are left.
#[test]
fn a_resolve_that_makes_no_progress_stops_by_itself() {
    let m = garment("tshirt_collapsed_deep.obj");
    let opts = ResolveOptions::default();
    let out = resolve(&m, &opts, |_| {}).unwrap();
    let s = &out.summary;
    assert!(!s.clean, "{s:?}");
    assert!(s.iterations < opts.max_iters, "{s:?}");
    let why = s.stopped.as_deref().unwrap_or("");
    assert!(why.contains("no fewer intersecting pairs"), "{why}");
    assert!(s.final_pairs < s.initial_pairs / 10, "{s:?}");
    assert_eq!(
        analyze(&out.mesh).unwrap().intersecting_pairs.len(),
        s.final_pairs
    );
    assert!(
        s.left.as_deref().unwrap_or("").contains("paths left"),
        "{s:?}"
    );
}

/// A resolve that cannot finish names the paths it leaves.
#[test]
fn a_resolve_that_runs_out_names_the_paths_left() {
    let m = garment("tshirt_collapsed.obj");
    let opts = ResolveOptions {
        max_iters: 2,
        ..ResolveOptions::default()
    };
    let out = resolve(&m, &opts, |_| {}).unwrap();
    let s = out.summary;
    assert!(!s.clean);
    let left = s.left.as_deref().unwrap_or("");
    assert!(left.contains("paths left at iteration 1"), "{left}");
    assert!(left.contains("when the iterations ran out"), "{left}");
    assert!(left.contains("CLOSED"), "{left}");
    assert!(left.contains("path 0 "), "{left}");
    // Each path named is one of the returned mesh's, at a pair of triangles that intersect
    // there, with its loop vertices.
    let a = analyze(&out.mesh).unwrap();
    assert_eq!(s.left_paths.len(), a.paths.len().min(8));
    for (l, p) in s.left_paths.iter().zip(&a.paths) {
        assert_eq!((l.id, l.kind, l.partner), (p.id, p.kind.name(), p.partner));
        assert_eq!(l.loop_vertices, p.loop_vertices);
        let pair = l.pair.expect("a path has a segment");
        assert!(a.intersecting_pairs.contains(&pair), "{pair:?}");
    }
}
