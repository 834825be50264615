//! The `untangle analyze` and `untangle scene` commands, run as a user runs them.

use crate::common;

use common::{fixture, BAD_INPUTS};
use serde_json::Value;
use std::collections::BTreeSet;
use std::path::Path;
use std::process::{Command, Output};

fn untangle(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_untangle"))
        .args(args)
        .output()
        .expect("the binary runs")
}

fn analyze_json(path: &Path) -> (Output, Value) {
    let out = untangle(&["analyze", path.to_str().unwrap(), "--json"]);
    assert_eq!(
        out.status.code(),
        Some(0),
        "stderr: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        out.stderr.is_empty(),
        "stderr not empty: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    // The whole of stdout is one JSON object and nothing else.
    let v: Value = serde_json::from_slice(&out.stdout).expect("stdout is exactly one JSON value");
    (out, v)
}

const TOP_KEYS: &[&str] = &[
    "vertices",
    "triangles",
    "components",
    "segments",
    "intersecting_pairs",
    "paths",
    "timings_ms",
];
/// Documented extra fields (the issue allows extras).
const EXTRA_KEYS: &[&str] = &["paths_by_kind", "seam_edges"];
/// Present for an OBJ input only.
const OBJ_KEYS: &[&str] = &["intersecting_faces"];
const PATH_KEYS: &[&str] = &[
    "id",
    "kind",
    "partner",
    "split_from",
    "segments",
    "loop_vertices",
    "boundary_ends",
    "inside_vertices",
];
const TIMING_KEYS: &[&str] = &["broad", "narrow", "paths", "regions", "total"];

fn keys(v: &Value) -> BTreeSet<String> {
    v.as_object().expect("an object").keys().cloned().collect()
}

fn set(a: &[&str]) -> BTreeSet<String> {
    a.iter().map(|s| s.to_string()).collect()
}

/// Checks the report's shape: exactly the required keys (plus documented extras), right types.
fn check_shape(v: &Value) {
    let mut want = set(TOP_KEYS);
    want.extend(set(EXTRA_KEYS));
    if v.get("intersecting_faces").is_some() {
        want.extend(set(OBJ_KEYS));
    }
    assert_eq!(keys(v), want);
    for k in ["vertices", "triangles", "components", "segments"] {
        assert!(v[k].is_u64(), "{k} is not a count: {}", v[k]);
    }
    assert_eq!(keys(&v["timings_ms"]), set(TIMING_KEYS));
    for k in TIMING_KEYS {
        assert!(
            v["timings_ms"][k].as_f64().is_some_and(|t| t >= 0.0),
            "timing {k}"
        );
    }
    let pairs = v["intersecting_pairs"].as_array().unwrap();
    let mut last: Option<(u64, u64)> = None;
    for p in pairs {
        let a = p[0].as_u64().unwrap();
        let b = p[1].as_u64().unwrap();
        assert_eq!(p.as_array().unwrap().len(), 2);
        assert!(a < b, "pair {p} not ordered");
        assert!(last < Some((a, b)), "pairs not sorted and unique");
        last = Some((a, b));
    }
    let kinds = ["CLOSED", "LL", "BLI", "BLB", "BB", "BI", "II"];
    let paths = v["paths"].as_array().unwrap();
    for (i, p) in paths.iter().enumerate() {
        assert_eq!(keys(p), set(PATH_KEYS));
        assert_eq!(p["id"].as_u64(), Some(i as u64));
        assert!(
            kinds.contains(&p["kind"].as_str().unwrap()),
            "kind {}",
            p["kind"]
        );
        assert!(p["partner"].as_u64().unwrap() < paths.len() as u64);
        assert!(
            p["split_from"].is_null()
                || ["EIGHT", "CROSS", "BLLB"].contains(&p["split_from"].as_str().unwrap())
        );
    }
    assert_eq!(keys(&v["paths_by_kind"]), set(&kinds));
    let counted: u64 = kinds
        .iter()
        .map(|k| v["paths_by_kind"][k].as_u64().unwrap())
        .sum();
    assert_eq!(counted, paths.len() as u64);
}

#[test]
fn every_bad_input_exits_2_with_one_line_naming_problem_and_place() {
    for case in BAD_INPUTS {
        for json in [false, true] {
            let path = fixture(case.file);
            let mut args = vec!["analyze", path.to_str().unwrap()];
            if json {
                args.push("--json");
            }
            let out = untangle(&args);
            assert_eq!(out.status.code(), Some(2), "{}", case.file);
            assert!(out.stdout.is_empty(), "{}: stdout not empty", case.file);
            let err = String::from_utf8(out.stderr).unwrap();
            let line = err.strip_suffix('\n').expect("ends in a newline");
            assert!(line.starts_with("error: "), "{line}");
            case.check(line);
        }
    }
}

#[test]
fn unreadable_and_unknown_files_exit_2() {
    let out = untangle(&["analyze", "/nonexistent/cloth.obj"]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(
        err.starts_with("error: /nonexistent/cloth.obj: cannot read"),
        "{err}"
    );
    assert_eq!(err.lines().count(), 1);

    let out = untangle(&[
        "analyze",
        fixture("quad.obj").with_extension("stl").to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(err.contains("unknown mesh format"), "{err}");
}

#[test]
fn clean_mesh_json_has_exactly_the_report_keys() {
    let (_, v) = analyze_json(&fixture("quad.obj"));
    check_shape(&v);
    assert_eq!(v["vertices"], 4);
    assert_eq!(v["triangles"], 2);
    assert_eq!(v["components"], 1);
    assert_eq!(v["segments"], 0);
    assert_eq!(v["intersecting_pairs"], Value::Array(vec![]));
    assert_eq!(v["paths"], Value::Array(vec![]));
}

#[test]
fn ply_and_seam_meshes_analyse() {
    for f in [
        "quad_ascii.ply",
        "seam_texcoord.ply",
        "seam.obj",
        "polygon.obj",
    ] {
        let (_, v) = analyze_json(&fixture(f));
        check_shape(&v);
        assert_eq!(v["components"], 1, "{f}");
    }
    let (_, v) = analyze_json(&fixture("cards.obj"));
    assert_eq!(v["components"], 2);
    assert_eq!(v["vertices"], 8);
}

#[test]
fn text_summary_gives_counts_and_timings() {
    let out = untangle(&["analyze", fixture("polygon.obj").to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(0));
    let s = String::from_utf8(out.stdout).unwrap();
    assert!(
        s.contains("polygon.obj: 7 vertices, 5 triangles, 1 component\n"),
        "{s}"
    );
    assert!(s.contains("timings (ms): broad "), "{s}");
}

/// Two cards slotted into each other: one segment, a BI path on each card, partners of each
/// other, no inside region (the paper's BI/BI case is resolved by pushing at the boundary).
#[test]
fn slotted_cards_give_two_bi_paths() {
    let (_, v) = analyze_json(&fixture("cards.obj"));
    check_shape(&v);
    assert_eq!(v["segments"], 1);
    assert_eq!(v["intersecting_pairs"], serde_json::json!([[1, 2]]));
    let paths = v["paths"].as_array().unwrap();
    assert_eq!(paths.len(), 2);
    for (i, p) in paths.iter().enumerate() {
        assert_eq!(p["kind"], "BI");
        assert_eq!(p["partner"], (1 - i) as u64);
        assert_eq!(p["split_from"], Value::Null);
        assert_eq!(p["segments"], 1);
        assert_eq!(p["boundary_ends"], 1);
        assert_eq!(p["loop_vertices"], serde_json::json!([]));
        assert_eq!(p["inside_vertices"], serde_json::json!([]));
    }
    assert_eq!(v["paths_by_kind"]["BI"], 2);

    let out = untangle(&["analyze", fixture("cards.obj").to_str().unwrap()]);
    assert_eq!(
        out.status.code(),
        Some(0),
        "a tangled mesh is analysed: exit 0"
    );
    let s = String::from_utf8(out.stdout).unwrap();
    assert!(s.contains("paths by kind: BI 2"), "{s}");
}

#[test]
fn scene_list_and_unknown_scene() {
    let out = untangle(&["scene", "--list"]);
    assert_eq!(out.status.code(), Some(0));
    let listed: Vec<String> = String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .map(str::to_string)
        .collect();
    assert_eq!(listed, untangle::scenes::NAMES.to_vec());

    let out = untangle(&["scene", "no-such-scene"]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8(out.stderr).unwrap();
    assert_eq!(err.lines().count(), 1);
    assert!(
        err.starts_with("error: unknown scene `no-such-scene`"),
        "{err}"
    );

    let out = untangle(&["scene"]);
    assert_eq!(
        out.status.code(),
        Some(2),
        "a missing name is a usage error"
    );
}

/// Every built-in scene written by `untangle scene` reads back as the same mesh and analyses.
#[test]
fn every_scene_round_trips_through_the_command_line() {
    let dir = std::env::temp_dir().join(format!("untangle-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for name in untangle::scenes::NAMES {
        let mesh = untangle::scenes::build(name, None).unwrap();
        let path = dir.join(format!("{name}.obj"));
        let out = untangle(&["scene", name, "-o", path.to_str().unwrap()]);
        assert_eq!(
            out.status.code(),
            Some(0),
            "{name}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let back = untangle::io::read_mesh(&path).unwrap();
        assert_eq!(back, mesh, "{name}");
        // To stdout: the same bytes.
        let out = untangle(&["scene", name]);
        assert_eq!(out.status.code(), Some(0));
        assert_eq!(out.stdout, std::fs::read(&path).unwrap(), "{name}");
        let (_, v) = analyze_json(&path);
        check_shape(&v);
        assert_eq!(v["triangles"], mesh.triangles.len() as u64, "{name}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
