//! `untangle resolve` and `untangle render` end to end (the binary, its exit codes and outputs).
//! Needs `cli::resolve` and `cli::render` wired into `src/cli/mod.rs`.

use std::path::{Path, PathBuf};
use std::process::Command;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_untangle"))
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("untangle-cli-resp-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d.join(name)
}

/// Two 17x17 sheets, the first with a bump through the second (a CLOSED pair).
fn write_bump(path: &Path) {
    let n = 17;
    let mut s = String::new();
    let mut faces = String::new();
    for sheet in 0..2 {
        for j in 0..n {
            for i in 0..n {
                let (u, v) = (i as f64 / (n - 1) as f64, j as f64 / (n - 1) as f64);
                let r = ((u - 0.5f64).powi(2) + (v - 0.5f64).powi(2)).sqrt();
                let z = if sheet == 1 {
                    1.0
                } else if r < 0.25 {
                    1.25
                } else {
                    0.0
                };
                s += &format!("v {} {} {}\nvt {} {}\n", 2.0 * u, 2.0 * v, z, u, v);
            }
        }
        let o = sheet * n * n + 1;
        for j in 0..n - 1 {
            for i in 0..n - 1 {
                let a = o + j * n + i;
                let (b, c, d) = (a + 1, a + n + 1, a + n);
                faces += &format!("f {a}/{a} {b}/{b} {c}/{c}\nf {a}/{a} {c}/{c} {d}/{d}\n");
            }
        }
    }
    std::fs::write(path, s + &faces).unwrap();
}

/// A tiny OBJ reader for these tests (`v`, `vt`, `f a/ta b/tb c/tc`), independent of `io`.
fn read_obj(path: &Path) -> untangle::mesh::Mesh {
    let mut m = untangle::mesh::Mesh::default();
    for line in std::fs::read_to_string(path).unwrap().lines() {
        let t: Vec<&str> = line.split_whitespace().collect();
        match t.first() {
            Some(&"v") => m.positions.push([
                t[1].parse().unwrap(),
                t[2].parse().unwrap(),
                t[3].parse().unwrap(),
            ]),
            Some(&"vt") => m.uvs.push([t[1].parse().unwrap(), t[2].parse().unwrap()]),
            Some(&"f") => {
                let c: Vec<(u32, u32)> = t[1..4]
                    .iter()
                    .map(|x| {
                        let mut it = x.split('/');
                        let v: u32 = it.next().unwrap().parse().unwrap();
                        let vt: u32 = it.next().unwrap().parse().unwrap();
                        (v - 1, vt - 1)
                    })
                    .collect();
                m.triangles.push([c[0].0, c[1].0, c[2].0]);
                m.tri_uvs.push([c[0].1, c[1].1, c[2].1]);
            }
            _ => {}
        }
    }
    m
}

#[test]
fn resolve_writes_an_untangled_mesh_and_reports_json() {
    let (input, output) = (tmp("bump.obj"), tmp("bump-out.obj"));
    write_bump(&input);
    let out = bin()
        .args([
            "resolve",
            input.to_str().unwrap(),
            "-o",
            output.to_str().unwrap(),
            "--json",
        ])
        .output()
        .unwrap();
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    let lines: Vec<serde_json::Value> = text
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert!(lines.len() >= 2);
    assert_eq!(lines[0]["iteration"], 0);
    assert_eq!(lines[0]["paths"]["CLOSED"], 2);
    assert!(lines[0]["intersecting_pairs"].as_u64().unwrap() > 0);
    let summary = &lines.last().unwrap()["summary"];
    assert_eq!(summary["clean"], true);
    assert_eq!(summary["final_pairs"], 0);
    let (before, after) = (read_obj(&input), read_obj(&output));
    assert!(!untangle::gia::analyze(&before).unwrap().is_clean());
    assert!(untangle::gia::analyze(&after).unwrap().is_clean());
    assert_eq!(after.triangles, before.triangles);
    assert_eq!(after.uvs, before.uvs);
}

/// A resolve that cannot finish says where each path left is, in the file's numbering (an
/// OBJ's faces and vertices from 1), and the faces are those `analyze` finds intersecting.
#[test]
fn a_resolve_that_runs_out_says_where_the_paths_left_are_as_the_file_counts() {
    let input =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/garments/tshirt_collapsed.obj");
    let output = tmp("left.obj");
    let run = bin()
        .args(["resolve", "--max-iters", "2", "-o"])
        .arg(&output)
        .arg(&input)
        .output()
        .unwrap();
    assert_eq!(run.status.code(), Some(1));
    let text = String::from_utf8_lossy(&run.stdout);
    let at = text.find("where: path 0: face ").expect(&text);
    let faces: Vec<u64> = text[at..]
        .split(';')
        .next()
        .unwrap()
        .split("face ")
        .skip(1)
        .map(|w| w.split(' ').next().unwrap().parse().unwrap())
        .collect();
    assert_eq!(faces.len(), 2, "{text}");
    assert!(text[at..].contains("(from 1)"), "{text}");
    let report = bin()
        .args(["analyze", "--json"])
        .arg(&output)
        .output()
        .unwrap();
    let report: serde_json::Value = serde_json::from_slice(&report.stdout).unwrap();
    let pairs = report["intersecting_faces"].as_array().unwrap();
    assert!(
        pairs.iter().any(|p| p[0] == faces[0] && p[1] == faces[1]),
        "faces {faces:?} are not an intersecting pair of the output"
    );
    // The JSON summary gives the same pair as the file's faces.
    let run = bin()
        .args(["resolve", "--json", "--max-iters", "2", "-o"])
        .arg(&output)
        .arg(&input)
        .output()
        .unwrap();
    let last = String::from_utf8_lossy(&run.stdout);
    let summary: serde_json::Value = serde_json::from_str(last.lines().last().unwrap()).unwrap();
    let first = &summary["summary"]["left_paths"][0];
    assert_eq!(first["faces"], serde_json::json!(faces), "{first}");
}

#[test]
fn resolve_exit_codes() {
    let (input, output) = (tmp("bump2.obj"), tmp("bump2-out.obj"));
    write_bump(&input);
    // Iterations run out: exit 1, the best mesh is still written.
    let out = bin()
        .args([
            "resolve",
            input.to_str().unwrap(),
            "-o",
            output.to_str().unwrap(),
            "--max-iters",
            "1",
        ])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert_eq!(read_obj(&output).triangles.len(), 2 * 2 * 16 * 16);
    // Bad input: exit 2 with a message.
    let bad = tmp("bad.obj");
    std::fs::write(&bad, "v 0 0 0\nf 1 2 3\n").unwrap();
    for args in [
        vec![
            "resolve",
            bad.to_str().unwrap(),
            "-o",
            output.to_str().unwrap(),
        ],
        vec![
            "resolve",
            "/nonexistent/x.obj",
            "-o",
            output.to_str().unwrap(),
        ],
        vec![
            "render",
            bad.to_str().unwrap(),
            "-o",
            tmp("bad.png").to_str().unwrap(),
        ],
    ] {
        let out = bin().args(&args).output().unwrap();
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        assert!(!out.stderr.is_empty());
    }
    // Bad settings file: exit 2, naming the field.
    let cfg = tmp("bad.toml");
    std::fs::write(&cfg, "stifness = 1.0\n").unwrap();
    let out = bin()
        .args([
            "resolve",
            input.to_str().unwrap(),
            "-o",
            output.to_str().unwrap(),
            "--settings",
            cfg.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("stifness"));
}

#[test]
fn resolve_settings_take_resolve_keys_on_top_and_response_keys_in_a_table() {
    let (input, output) = (tmp("bump4.obj"), tmp("bump4-out.obj"));
    write_bump(&input);
    let run = |text: &str| {
        let cfg = tmp("settings4.toml");
        std::fs::write(&cfg, text).unwrap();
        bin()
            .args([
                "resolve",
                input.to_str().unwrap(),
                "-o",
                output.to_str().unwrap(),
                "--json",
                "--settings",
                cfg.to_str().unwrap(),
            ])
            .output()
            .unwrap()
    };
    let out = run("polish_rounds = 2\nrelax_iterations = 25\n[response]\nstiffness = 80.0\n");
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // Each misplaced or unknown key is refused by name, at either level: exit 2.
    for (text, named) in [
        ("stiffness = 80.0\n", "[response]"),
        ("[response]\npolish_rounds = 2\n", "polish_rounds"),
        ("[response]\nstifness = 80.0\n", "stifness"),
        ("polish_round = 2\n", "polish_round"),
        ("max_step = -1.0\n", "max_step"),
    ] {
        let out = run(text);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{text:?}: {err}");
        assert!(err.contains(named), "{text:?}: {err}");
    }
}

#[test]
fn render_writes_a_png_of_the_requested_views() {
    let input = tmp("bump3.obj");
    write_bump(&input);
    for (view, panels) in [("uv", 1), ("world", 1), ("both", 2)] {
        let png = tmp(&format!("bump-{view}.png"));
        let out = bin()
            .args([
                "render",
                input.to_str().unwrap(),
                "-o",
                png.to_str().unwrap(),
                "--view",
                view,
                "--size",
                "256",
            ])
            .output()
            .unwrap();
        assert_eq!(
            out.status.code(),
            Some(0),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let pm = tiny_skia::Pixmap::decode_png(&std::fs::read(&png).unwrap()).unwrap();
        assert_eq!(pm.width(), 256 * panels);
        assert!(pm.height() > 256);
        let red = untangle::render::kind_color(untangle::gia::PathKind::Closed);
        // Path pixels in the panels (the legend's swatch, below them, not counted).
        let w = pm.width() as usize;
        let n = pm.pixels()[..w * 256]
            .iter()
            .filter(|c| {
                let c = c.demultiply();
                [c.red(), c.green(), c.blue()] == red
            })
            .count();
        assert!(
            n > 100 * panels as usize,
            "{view}: {n} CLOSED-coloured pixels"
        );
    }
}
