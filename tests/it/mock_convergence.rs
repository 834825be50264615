//! The mock's convergence end to end: `untangle serve --session S` and
//! `untangle mock --session S --scene X --size N --frames F --json` as two processes. The mock
//! declares its vertex masses and time step (the corrections come in physical units; it adds
//! their `velocity` as sent) and, after the drop that tangles it, handles its own
//! self-collision (vertex-triangle and edge-edge, pairs with a flagged vertex dropped). With the
//! daemon, the cloth's tangles reach zero and stay there (every one of the last `TAIL` frames
//! clean); with `--no-untangle` they do not: with collision on, the tangle is locked in.
//!
//! The matrix is every mock scene at sizes where this holds with the daemon's default
//! settings, the default demo (drape 24) among them, with collision (the default) and without
//! (`--no-collision`), and the default demo at 1 g and 0.1 g a vertex, which must untangle in
//! about the same number of frames; every asserted cell also holds at time steps a little off
//! the default. Where it does not hold yet (drape 32, offset 24 and 32, with collision and
//! without: drape 32 with collision holds at 1/60 s exactly but not at 1/60 s +- 0.1%;
//! `untangle::mock::run_in_process_with` runs the same frames in one process), it is not
//! asserted here.

use crate::common;

use common::ipc::{bin, session, Daemon};
use std::process::{Command, Stdio};

/// Frames simulated per run (10 s of simulated time at 60 frames a second).
const FRAMES: usize = 600;
/// The last frames that must all be clean (with the daemon) or all tangled (without): the last
/// 20%.
const TAIL: usize = FRAMES / 5;

/// Runs the mock against a fresh daemon with `extra` arguments: per-frame intersecting pairs,
/// and the summary.
fn run(scene: &str, size: usize, untangle: bool, extra: &[&str]) -> (Vec<u64>, serde_json::Value) {
    let s = session(&format!("{scene}-{size}"));
    let _d = Daemon::start(&s, None);
    let size_arg = size.to_string();
    let frames_arg = FRAMES.to_string();
    let mut args = vec![
        "mock",
        "--session",
        &s,
        "--scene",
        scene,
        "--size",
        &size_arg,
        "--frames",
        &frames_arg,
        "--json",
    ];
    if !untangle {
        args.push("--no-untangle");
    }
    args.extend_from_slice(extra);
    let out = Command::new(bin())
        .args(&args)
        .env("RUST_LOG", "error")
        .stderr(Stdio::inherit())
        .output()
        .expect("run untangle mock");
    assert!(
        out.status.success(),
        "mock {args:?} failed: {:?}",
        out.status
    );
    let lines: Vec<serde_json::Value> = String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    let (summary, frames) = lines.split_last().expect("frame lines and a summary");
    assert_eq!(frames.len(), FRAMES, "{summary}");
    for (i, l) in frames.iter().enumerate() {
        assert_eq!(l["frame"], i as u64);
        assert_eq!(l["status"], "ok", "frame {i}: {l}");
    }
    assert_eq!(summary["frames"], FRAMES as u64);
    assert_eq!(
        (&summary["bad"], &summary["skipped"]),
        (&0.into(), &0.into())
    );
    let pairs = frames
        .iter()
        .map(|l| l["intersecting_pairs"].as_u64().unwrap())
        .collect();
    (pairs, summary.clone())
}

/// With the daemon (default settings): the cloth tangled, then the tangles reached zero and
/// stayed there. Returns the last tangled frame.
fn untangles_and_stays(scene: &str, size: usize, extra: &[&str]) -> usize {
    let pairs = untangled_pairs(scene, size, extra);
    pairs.iter().rposition(|&p| p > 0).unwrap()
}

/// [`untangles_and_stays`], returning the intersecting pairs of every frame.
fn untangled_pairs(scene: &str, size: usize, extra: &[&str]) -> Vec<u64> {
    let (pairs, summary) = run(scene, size, true, extra);
    assert!(
        summary["max_intersecting_pairs"].as_u64().unwrap() > 0,
        "{scene} {size} {extra:?} never tangled: {summary}"
    );
    assert_eq!(
        summary["final_intersecting_pairs"], 0,
        "{extra:?} {summary}"
    );
    let tail = &pairs[FRAMES - TAIL..];
    assert!(
        tail.iter().all(|&p| p == 0),
        "{scene} {size} {extra:?}: tangles in the last {TAIL} frames: {tail:?}"
    );
    pairs
}

/// Without the daemon's corrections: tangled at the end and in every one of the last frames.
/// Returns the intersecting pairs of every frame.
fn stays_tangled_without_the_daemon(scene: &str, size: usize, extra: &[&str]) -> Vec<u64> {
    let (pairs, summary) = run(scene, size, false, extra);
    assert!(
        summary["final_intersecting_pairs"].as_u64().unwrap() > 0,
        "{extra:?} {summary}"
    );
    let tail = &pairs[FRAMES - TAIL..];
    assert!(
        tail.iter().all(|&p| p > 0),
        "{scene} {size} {extra:?} untangled by itself: {tail:?}"
    );
    pairs
}

/// `untangle::mock::run_in_process` (the sweeps' harness, `examples/mock_sweep.rs`) sees the
/// two-process run's frames exactly: `pairs`, per frame, of the same scene, size, daemon and
/// collision.
fn the_in_process_harness_sees_the_same(
    scene: &str,
    size: usize,
    untangle: bool,
    collision: bool,
    pairs: &[u64],
) {
    let cloth = untangle::mock::ClothSettings {
        self_collision: collision,
        ..Default::default()
    };
    let mut scene_state = untangle::mock::build_scene_with(scene, size, cloth).unwrap();
    let settings = untangle::response::ResponseSettings::default();
    let local =
        untangle::mock::run_in_process(&mut scene_state, FRAMES as u64, untangle, &settings)
            .unwrap();
    let local: Vec<u64> = local.into_iter().map(u64::from).collect();
    assert_eq!(
        local, pairs,
        "in process: untangle {untangle}, collision {collision}"
    );
}

const NO_COLLISION: &[&str] = &["--no-collision"];

#[test]
fn drape_8_untangles_and_stays_untangled() {
    untangles_and_stays("drape", 8, &[]);
}

#[test]
fn drape_12_untangles_and_stays_untangled() {
    untangles_and_stays("drape", 12, &[]);
}

#[test]
fn drape_16_untangles_and_stays_untangled() {
    untangles_and_stays("drape", 16, &[]);
}

/// The default demo; the in-process harness sees its frames exactly.
#[test]
fn drape_24_the_default_demo_untangles_and_stays_untangled() {
    let pairs = untangled_pairs("drape", 24, &[]);
    the_in_process_harness_sees_the_same("drape", 24, true, true, &pairs);
}

#[test]
fn offset_6_untangles_and_stays_untangled() {
    untangles_and_stays("offset", 6, &[]);
}

#[test]
fn offset_12_untangles_and_stays_untangled() {
    untangles_and_stays("offset", 12, &[]);
}

#[test]
fn offset_16_untangles_and_stays_untangled() {
    untangles_and_stays("offset", 16, &[]);
}

/// Without collision of its own the mock declares `self_contact` daemon, and the daemon also
/// keeps its layers apart, so a cell may never tangle at all: it must end clean and stay clean
/// over the last 20%, where without the daemon it ends tangled in each of those frames.
fn holds_where_it_stays_tangled_without_the_daemon(scene: &str, size: usize) {
    let (pairs, summary) = run(scene, size, true, NO_COLLISION);
    assert_eq!(summary["final_intersecting_pairs"], 0, "{summary}");
    let tail = &pairs[FRAMES - TAIL..];
    assert!(
        tail.iter().all(|&p| p == 0),
        "{scene} {size} without collision: tangles in the last {TAIL} frames: {tail:?}"
    );
    stays_tangled_without_the_daemon(scene, size, NO_COLLISION);
}

#[test]
fn drape_8_holds_without_collision() {
    holds_where_it_stays_tangled_without_the_daemon("drape", 8);
}

/// The in-process harness sees its frames exactly.
#[test]
fn drape_24_untangles_without_collision() {
    let pairs = untangled_pairs("drape", 24, NO_COLLISION);
    the_in_process_harness_sees_the_same("drape", 24, true, false, &pairs);
}

#[test]
fn offset_12_holds_without_collision() {
    holds_where_it_stays_tangled_without_the_daemon("offset", 12);
}

#[test]
fn offset_16_holds_without_collision() {
    holds_where_it_stays_tangled_without_the_daemon("offset", 16);
}

/// A tangle is chaotic: a cell that holds at 1/60 s by luck fails a little off it. Each cell
/// asserted above also holds at time steps 0.3% shorter and longer (in one process: the same
/// frames as the two-process run, see [`the_in_process_harness_sees_the_same`]). A perturbed run
/// may be kept from tangling at all; it must end clean and stay clean over the last 20%. With
/// collision at least one of the two must have tangled; without, the same run without the
/// daemon must end tangled.
fn holds_off_the_default_time_step(collision: bool, cells: &[(&str, usize)]) {
    for &(scene, size) in cells {
        let mut peak = 0;
        for factor in [0.997f32, 1.003] {
            let base = untangle::mock::ClothSettings::default();
            let dt = base.dt * factor;
            let cloth = untangle::mock::ClothSettings {
                self_collision: collision,
                dt,
                ..base
            };
            let mut sc = untangle::mock::build_scene_with(scene, size, cloth.clone()).unwrap();
            let settings = untangle::response::ResponseSettings::default();
            let pairs =
                untangle::mock::run_in_process(&mut sc, FRAMES as u64, true, &settings).unwrap();
            let tail = &pairs[FRAMES - TAIL..];
            assert!(
                tail.iter().all(|&p| p == 0),
                "{scene} {size}, collision {collision}, dt {dt} s: tangles in the last {TAIL} \
                 frames: {tail:?}"
            );
            peak = peak.max(pairs.iter().copied().max().unwrap_or(0));
            if !collision {
                let mut sc = untangle::mock::build_scene_with(scene, size, cloth).unwrap();
                let alone =
                    untangle::mock::run_in_process(&mut sc, FRAMES as u64, false, &settings)
                        .unwrap();
                assert!(
                    alone.last().is_some_and(|&p| p > 0),
                    "{scene} {size}, dt {dt} s: untangled without the daemon too"
                );
            }
        }
        assert!(
            !collision || peak > 0,
            "{scene} {size}, collision {collision}: never tangled at either step"
        );
    }
}

#[test]
fn cells_with_collision_hold_off_the_default_time_step() {
    holds_off_the_default_time_step(
        true,
        &[
            ("drape", 8),
            ("drape", 12),
            ("drape", 16),
            ("drape", 24),
            ("offset", 6),
            ("offset", 12),
            ("offset", 16),
        ],
    );
}

#[test]
fn cells_without_collision_hold_off_the_default_time_step() {
    holds_off_the_default_time_step(
        false,
        &[("drape", 8), ("drape", 24), ("offset", 12), ("offset", 16)],
    );
}

/// A cloth of 1 g vertices and one of 0.1 g vertices, same shape, same
/// tangle, untangle in about the same number of steps (with collision and without).
#[test]
fn one_gram_and_a_tenth_of_a_gram_untangle_alike() {
    for collision in [&[][..], NO_COLLISION] {
        let heavy = untangles_and_stays(
            "drape",
            24,
            &[&["--vertex-mass", "0.001"], collision].concat(),
        );
        let light = untangles_and_stays(
            "drape",
            24,
            &[&["--vertex-mass", "0.0001"], collision].concat(),
        );
        let slack = 10.max(heavy / 5);
        assert!(
            heavy.abs_diff(light) <= slack,
            "{collision:?}: last tangled frame {heavy} at 1 g, {light} at 0.1 g"
        );
    }
}

#[test]
fn drape_8_stays_tangled_with_no_untangle() {
    stays_tangled_without_the_daemon("drape", 8, &[]);
}

#[test]
fn offset_12_stays_tangled_with_no_untangle() {
    stays_tangled_without_the_daemon("offset", 12, &[]);
}

/// The in-process harness sees its frames exactly.
#[test]
fn drape_24_stays_tangled_with_no_untangle() {
    let pairs = stays_tangled_without_the_daemon("drape", 24, &[]);
    the_in_process_harness_sees_the_same("drape", 24, false, true, &pairs);
}

#[test]
fn drape_32_stays_tangled_with_no_untangle() {
    stays_tangled_without_the_daemon("drape", 32, &[]);
}

#[test]
fn drape_24_stays_tangled_with_no_untangle_and_no_collision() {
    stays_tangled_without_the_daemon("drape", 24, NO_COLLISION);
}

#[test]
fn offset_12_stays_tangled_with_no_untangle_and_no_collision() {
    stays_tangled_without_the_daemon("offset", 12, NO_COLLISION);
}
