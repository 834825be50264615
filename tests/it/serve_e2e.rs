//! End-to-end tests of the daemon: `untangle serve` and the mock simulator run as separate
//! processes; hostile frames come from a raw iceoryx2 publisher. Each test uses its own session.
//! The binary is `CARGO_BIN_EXE_untangle`, or `UNTANGLE_BIN` when set.

use iceoryx2::prelude::*;

use crate::common;

use common::ipc::{
    bin, grid, session, sigterm, status_name, vm_rss_kib, wait_exit, Daemon, RawPeer,
};
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};
use untangle_client::{Client, ClientError, ClientOptions};
use untangle_proto::{uv_mode, MeshHeader, StateHeader, VertexCorrection, MAGIC, PROTOCOL_VERSION};

#[test]
fn mock_frames_are_answered_across_processes() {
    let s = session("mock");
    let _d = Daemon::start(&s, None);
    let out = Command::new(bin())
        .args([
            "mock",
            "--session",
            &s,
            "--frames",
            "40",
            "--size",
            "10",
            "--json",
        ])
        .env("RUST_LOG", "warn")
        .stderr(Stdio::inherit())
        .output()
        .expect("run mock");
    assert!(out.status.success(), "mock failed: {:?}", out.status);
    let text = String::from_utf8(out.stdout).unwrap();
    let lines: Vec<serde_json::Value> = text
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), 41, "40 frame lines and a summary");
    for (i, l) in lines[..40].iter().enumerate() {
        assert_eq!(l["frame"], i as u64);
        assert_eq!(l["status"], "ok");
    }
    let summary = &lines[40];
    for key in [
        "frames",
        "final_intersecting_pairs",
        "max_intersecting_pairs",
        "skipped",
        "bad",
        "round_trip_ms_p50",
        "round_trip_ms_p99",
    ] {
        assert!(summary.get(key).is_some(), "summary lacks {key}: {summary}");
    }
    assert_eq!(summary["frames"], 40);
    assert_eq!(summary["bad"], 0);
    assert!(summary["round_trip_ms_p99"].as_f64().unwrap() > 0.0);
}

#[test]
fn bad_frames_get_error_statuses_and_the_next_good_frame_is_answered() {
    let s = session("bad");
    let d = Daemon::start(&s, None);
    let mut client = d.client();
    let (tris, uvs, pos) = grid();
    client.set_mesh(&tris, &uvs).unwrap();
    // A raw peer with a mesh of its own (each client has its own).
    let raw = RawPeer::open(&s);
    let generation = 0x6e0d;
    let (st, reason) = raw.send_mesh(
        MeshHeader::new(generation, 9, 8, 9, uv_mode::PER_VERTEX),
        &common::ipc::mesh_words(&tris, &uvs),
    );
    assert_eq!(status_name(st), "ok", "{reason}");
    let flat: Vec<f32> = pos.iter().flatten().copied().collect();
    let good = |frame| StateHeader::new(generation, frame, 9, 0, 0);

    let (st, _) = raw.send_state(good(1), &flat);
    assert_eq!(status_name(st), "ok");

    let mut nan = flat.clone();
    nan[7] = f32::NAN;
    let (st, reason) = raw.send_state(good(2), &nan);
    assert_eq!(status_name(st), "non_finite");
    assert!(reason.contains("vertex 2"), "{reason}");
    let mut inf = flat.clone();
    inf[0] = f32::NEG_INFINITY;
    assert_eq!(status_name(raw.send_state(good(3), &inf).0), "non_finite");

    let mut h = good(4);
    h.magic = 0xdead_beef;
    let (st, reason) = raw.send_state(h, &flat);
    assert_eq!(status_name(st), "bad_magic");
    assert!(reason.contains("magic"), "{reason}");

    let mut h = good(5);
    h.version = PROTOCOL_VERSION + 1;
    assert_eq!(status_name(raw.send_state(h, &flat).0), "bad_version");

    let mut h = good(6);
    h.generation = generation ^ 0x5555;
    let (st, reason) = raw.send_state(h, &flat);
    assert_eq!(status_name(st), "unknown_generation");
    assert!(reason.contains("send the mesh"), "{reason}");

    let mut h = good(7);
    h.vertex_count = 8;
    assert_eq!(
        status_name(raw.send_state(h, &flat[..24]).0),
        "vertex_count_mismatch"
    );

    assert_eq!(
        status_name(raw.send_state(good(8), &flat[..26]).0),
        "payload_size_mismatch"
    );

    // The daemon kept serving: the next good frame is answered with one correction per vertex.
    let answer = client.step(9, &pos).unwrap();
    assert!(answer.is_ok(), "{}", answer.reason());
    assert_eq!(answer.corrections().len(), 9);
    drop(answer);

    // Each client's counters are its own: the raw peer's bad frames are not the client's.
    let stats = raw.stats();
    assert_eq!(stats.magic, MAGIC);
    assert_eq!(stats.bad, 7);
    assert_eq!(stats.answered, 1);
    assert_eq!(stats.frames_in, stats.answered + stats.bad + stats.skipped);
    let stats = client.stats().unwrap();
    assert_eq!((stats.bad, stats.answered, stats.frames_in), (0, 1, 1));
}

#[test]
fn bad_meshes_are_rejected_with_a_reason_and_a_good_one_is_then_accepted() {
    let s = session("mesh");
    let d = Daemon::start(&s, Some("[limits]\nmax_vertices = 100\n"));
    let mut client = d.client();
    let (tris, uvs, pos) = grid();

    let mut bad = tris.clone();
    bad[3][1] = 99;
    match client.set_mesh(&bad, &uvs) {
        Err(ClientError::MeshRejected { status, reason }) => {
            assert_eq!(status, "index_out_of_range");
            assert!(reason.contains("99"), "{reason}");
        }
        other => panic!("expected a rejection, got {:?}", other.err()),
    }

    // A triangle with a repeated corner.
    let mut repeated = tris.clone();
    repeated.push([0, 1, 1]);
    match client.set_mesh(&repeated, &uvs) {
        Err(ClientError::MeshRejected { status, reason }) => {
            assert_eq!(status, "invalid_mesh");
            assert!(reason.contains("zero area"), "{reason}");
        }
        other => panic!("expected a rejection, got {:?}", other.err()),
    }

    let big_uvs = vec![[0.5f32, 0.5]; 101];
    match client.set_mesh(&tris, &big_uvs) {
        Err(ClientError::MeshRejected { status, reason }) => {
            assert_eq!(status, "mesh_too_large");
            assert!(reason.contains("limit of 100"), "{reason}");
        }
        other => panic!("expected a rejection, got {:?}", other.err()),
    }

    let mut nan_uvs = uvs.clone();
    nan_uvs[4][0] = f32::NAN;
    match client.set_mesh(&tris, &nan_uvs) {
        Err(ClientError::MeshRejected { status, .. }) => assert_eq!(status, "non_finite"),
        other => panic!("expected a rejection, got {:?}", other.err()),
    }

    client.set_mesh(&tris, &uvs).unwrap();
    let answer = client.step(0, &pos).unwrap();
    assert!(answer.is_ok(), "{}", answer.reason());
    drop(answer);
    let stats = client.stats().unwrap();
    assert_eq!((stats.meshes_in, stats.meshes_bad), (5, 4));
}

#[test]
fn the_daemon_stops_cleanly_on_sigterm() {
    let s = session("term");
    let mut d = Daemon::start(&s, None);
    let mut client = d.client();
    let (tris, uvs, pos) = grid();
    client.set_mesh(&tris, &uvs).unwrap();
    assert!(client.step(0, &pos).unwrap().is_ok());
    drop(client);
    let status = d.stop().expect("the daemon exits within 10 s of SIGTERM");
    assert!(status.success(), "exit status {status}");
    // Its services are gone with it.
    match Client::connect(&s, ClientOptions::default()) {
        Err(ClientError::NoDaemon { .. }) => {}
        other => panic!("expected NoDaemon after shutdown, got {:?}", other.err()),
    }
}

#[test]
fn a_client_times_out_instead_of_hanging_when_the_daemon_dies() {
    let s = session("kill");
    let mut d = Daemon::start(&s, None);
    let mut client = Client::connect(
        &s,
        ClientOptions {
            timeout: Duration::from_millis(500),
            expected_vertices: 9,
        },
    )
    .unwrap();
    let (tris, uvs, pos) = grid();
    client.set_mesh(&tris, &uvs).unwrap();
    let mut child = d.child.take().unwrap();
    child.kill().unwrap();
    child.wait().unwrap();
    let t0 = Instant::now();
    match client.step(1, &pos) {
        Err(ClientError::Timeout { .. }) => {}
        other => panic!(
            "expected a timeout, got {:?}",
            other.err().map(|e| e.to_string())
        ),
    }
    assert!(t0.elapsed() < Duration::from_secs(3));
}

#[test]
fn connecting_to_a_session_nobody_serves_fails_at_once() {
    match Client::connect(&session("nobody"), ClientOptions::default()) {
        Err(ClientError::NoDaemon { session, .. }) => assert!(session.contains("nobody")),
        other => panic!("expected NoDaemon, got {:?}", other.err()),
    }
}

#[test]
fn the_in_process_daemon_stops_on_its_shutdown_flag_and_counts_frames() {
    use untangle::serve::{serve, NullProcessor, ServeSettings, Shutdown};
    let s = session("inproc");
    let shutdown = Shutdown::new();
    let flag = shutdown.clone();
    let name = s.clone();
    let daemon = std::thread::spawn(move || {
        let settings = ServeSettings {
            housekeeping_interval_ms: 20,
            ..ServeSettings::default()
        };
        serve(&name, &settings, &mut NullProcessor::default(), &flag)
    });
    let deadline = Instant::now() + Duration::from_secs(10);
    let mut client = loop {
        match Client::connect(&s, ClientOptions::default()) {
            Ok(c) => break c,
            Err(_) if Instant::now() < deadline => std::thread::sleep(Duration::from_millis(20)),
            Err(e) => panic!("{e}"),
        }
    };
    let (tris, uvs, pos) = grid();
    client.set_mesh(&tris, &uvs).unwrap();
    // Publish several frames without waiting: the newest wins, the others may be skipped.
    for f in 0..5 {
        client.publish(f, &pos).unwrap();
    }
    let last = client.wait(4).unwrap();
    assert_eq!(last.header().frame, 4);
    drop(last);
    drop(client);
    shutdown.trigger();
    let counters = daemon.join().unwrap().unwrap();
    eprintln!("{counters:?}");
    // Frames overwritten in the daemon's buffer are never received but still count as skipped.
    assert!(counters.frames_in <= 5 && counters.frames_in >= 1);
    assert_eq!(counters.answered + counters.skipped, 5);
    assert_eq!(counters.bad, 0);
}

/// Puts a force on one vertex per frame (vertex `frame % V`), sparsely, like a response would.
struct OneVertexProcessor {
    out: untangle::serve::FrameOutput,
    frame: usize,
}

impl untangle::serve::FrameProcessor for OneVertexProcessor {
    fn new_client(&self, _client: u32) -> Box<dyn untangle::serve::FrameProcessor> {
        Box::new(OneVertexProcessor {
            out: Default::default(),
            frame: 0,
        })
    }
    fn set_mesh(&mut self, _: &untangle::mesh::Mesh, _: &untangle::mesh::Topology) {}
    fn process(
        &mut self,
        _: &[f32],
        mesh: &mut untangle::mesh::Mesh,
        _: &untangle::mesh::Topology,
    ) -> Result<&untangle::serve::FrameOutput, untangle::serve::FrameError> {
        let n = mesh.vertex_count();
        self.out.clear(n);
        let v = self.frame % n;
        self.out.push(
            v as u32,
            untangle_proto::VertexCorrection {
                force: [1.0, 2.0, self.frame as f32],
                flags: untangle_proto::flags::INSIDE,
                ..Default::default()
            },
        );
        self.frame += 1;
        Ok(&self.out)
    }
}

#[test]
fn sparse_corrections_in_recycled_samples_hold_exactly_this_frames_values() {
    use untangle::serve::{serve, ServeSettings, Shutdown};
    let s = session("sparse");
    let shutdown = Shutdown::new();
    let flag = shutdown.clone();
    let name = s.clone();
    let daemon = std::thread::spawn(move || {
        let mut p = OneVertexProcessor {
            out: Default::default(),
            frame: 0,
        };
        serve(&name, &ServeSettings::default(), &mut p, &flag)
    });
    let deadline = Instant::now() + Duration::from_secs(10);
    let mut client = loop {
        match Client::connect(&s, ClientOptions::default()) {
            Ok(c) => break c,
            Err(_) if Instant::now() < deadline => std::thread::sleep(Duration::from_millis(20)),
            Err(e) => panic!("{e}"),
        }
    };
    let (tris, uvs, pos) = grid();
    client.set_mesh(&tris, &uvs).unwrap();
    // More frames than the publisher has samples, so samples are recycled many times.
    for f in 0..60u64 {
        let a = client.step(f, &pos).unwrap();
        assert!(a.is_ok());
        assert_eq!(a.header().flagged_vertices, 1);
        for (i, c) in a.corrections().iter().enumerate() {
            if i == f as usize % 9 {
                assert_eq!(c.force, [1.0, 2.0, f as f32]);
                assert_eq!(c.flags, untangle_proto::flags::INSIDE);
            } else {
                assert_eq!(
                    *c,
                    VertexCorrection::default(),
                    "frame {f}: stale entry at vertex {i}"
                );
            }
        }
    }
    drop(client);
    shutdown.trigger();
    daemon.join().unwrap().unwrap();
}

/// Starts `untangle mock` on session `s` and returns it with its first line, once written (its
/// mesh was accepted and a frame answered).
fn start_mock(s: &str) -> (std::process::Child, String) {
    let mut mock = Command::new(bin())
        .args([
            "mock",
            "--session",
            s,
            "--frames",
            "100000",
            "--size",
            "8",
            "--json",
        ])
        .env("RUST_LOG", "error")
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let mut out = std::io::BufReader::new(mock.stdout.take().unwrap());
    let mut first = String::new();
    std::io::BufRead::read_line(&mut out, &mut first).unwrap();
    // The pipe stays open until the mock is killed.
    mock.stdout = Some(out.into_inner());
    (mock, first)
}

#[test]
fn a_killed_simulator_is_cleaned_up_and_a_new_one_is_served() {
    let s = session("sigkill");
    let d = Daemon::start(&s, Some("housekeeping_interval_ms = 50\n"));
    // Three simulators killed mid-stream, each after its mesh was accepted and a frame answered;
    // the simulators after them are served all the same.
    for _ in 0..3 {
        let (mut mock, first) = start_mock(&s);
        assert!(first.contains("\"status\":\"ok\""), "{first}");
        mock.kill().unwrap();
        mock.wait().unwrap();
    }
    let out = Command::new(bin())
        .args([
            "mock",
            "--session",
            &s,
            "--frames",
            "20",
            "--size",
            "8",
            "--json",
        ])
        .env("RUST_LOG", "error")
        .stderr(Stdio::inherit())
        .output()
        .unwrap();
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    let summary: serde_json::Value = serde_json::from_str(text.lines().last().unwrap()).unwrap();
    assert_eq!(summary["frames"], 20);
    assert_eq!(summary["bad"], 0);
    // A new simulator is served, with counters of its own.
    let mut fresh = d.client();
    let (tris, uvs, pos) = grid();
    fresh.set_mesh(&tris, &uvs).unwrap();
    assert!(fresh.step(0, &pos).unwrap().is_ok());
    let stats = fresh.stats().unwrap();
    assert_eq!(
        (stats.meshes_in, stats.answered, stats.bad),
        (1, 1, 0),
        "{stats:?}"
    );
    drop(fresh);
    // A last simulator killed: the daemon's periodic cleanup (every 50 ms here) removes its dead
    // node. Any node being created cleans up dead nodes too, and other tests run alongside, so
    // what is checked is that the killed simulator's node is gone, not who removed it (a dead
    // node another program left on this machine is not this test's business).
    let (mut mock, _) = start_mock(&s);
    let pid = mock.id();
    mock.kill().unwrap();
    mock.wait().unwrap();
    let deadline = Instant::now() + Duration::from_secs(5);
    while dead_nodes_of(pid) > 0 {
        assert!(
            Instant::now() < deadline,
            "the killed simulator's dead node was not cleaned up"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    drop(d);
}

/// Dead iceoryx2 nodes on this machine that process `pid` created.
fn dead_nodes_of(pid: u32) -> usize {
    use iceoryx2::node::NodeView;
    let mut n = 0;
    Node::<ipc::Service>::list(Config::global_config(), |state| {
        if let NodeState::Dead(view) = state {
            let of = view.id().pid::<ipc::Service>().map(|p| p.value() as i64);
            if of.ok() == Some(pid as i64) {
                n += 1;
            }
        }
        CallbackProgression::Continue
    })
    .unwrap();
    n
}

#[test]
fn two_sessions_side_by_side_do_not_see_each_others_frames() {
    let (a, b) = (session("side-a"), session("side-b"));
    let (da, db) = (Daemon::start(&a, None), Daemon::start(&b, None));
    let (mut ca, mut cb) = (da.client(), db.client());
    let (tris, uvs, pos) = grid();
    ca.set_mesh(&tris, &uvs).unwrap();
    cb.set_mesh(&tris, &uvs).unwrap();
    for f in 0..10 {
        assert!(ca.step(f, &pos).unwrap().is_ok());
    }
    assert!(cb.step(0, &pos).unwrap().is_ok());
    let (sa, sb) = (ca.stats().unwrap(), cb.stats().unwrap());
    assert_eq!((sa.frames_in, sa.meshes_in), (10, 1));
    assert_eq!((sb.frames_in, sb.meshes_in), (1, 1));
}

/// Runs the mock against a fresh daemon and returns its per-frame pair counts and summary.
fn mock_run(name: &str, extra: &[&str]) -> (Vec<u64>, serde_json::Value) {
    let s = session(name);
    let _d = Daemon::start(&s, None);
    let out = Command::new(bin())
        .args([
            "mock",
            "--session",
            &s,
            "--scene",
            "drape",
            "--size",
            "24",
            "--frames",
            "600",
            "--json",
        ])
        .args(extra)
        .env("RUST_LOG", "error")
        .stderr(Stdio::inherit())
        .output()
        .unwrap();
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    let lines: Vec<serde_json::Value> = text
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    let (summary, frames) = lines.split_last().unwrap();
    let pairs = frames
        .iter()
        .map(|l| l["intersecting_pairs"].as_u64().unwrap())
        .collect();
    (pairs, summary.clone())
}

#[test]
fn with_the_daemon_the_mock_cloth_untangles_and_stays_so_and_without_it_stays_tangled() {
    let (pairs, summary) = mock_run("untangle", &[]);
    assert_eq!(summary["bad"], 0);
    assert!(
        summary["max_intersecting_pairs"].as_u64().unwrap() > 20,
        "{summary}"
    );
    assert_eq!(summary["final_intersecting_pairs"], 0, "{summary}");
    // The mock has no collision handling, so a small new tangle can form after it settles; the
    // daemon must clear it again: over the last 300 frames, clean at least 90% of the time and
    // never more than a few pairs.
    let tail = &pairs[300..];
    let clean = tail.iter().filter(|&&p| p == 0).count();
    assert!(
        clean * 10 >= tail.len() * 9,
        "clean in only {clean} of {} frames: {tail:?}",
        tail.len()
    );
    assert!(tail.iter().all(|&p| p <= 4), "tangles came back: {tail:?}");

    let (pairs, summary) = mock_run("baseline", &["--no-untangle"]);
    assert!(
        summary["final_intersecting_pairs"].as_u64().unwrap() > 20,
        "{summary}"
    );
    assert!(
        pairs[300..].iter().all(|&p| p > 0),
        "the baseline untangled by itself"
    );
}

#[test]
fn a_recorded_stream_replays_to_the_same_answers() {
    let s = session("record");
    let d = Daemon::start(&s, None);
    let file = std::env::temp_dir().join(format!("{s}.bin"));
    let run = |args: &[&str]| -> Vec<serde_json::Value> {
        let out = Command::new(bin())
            .args(args)
            .env("RUST_LOG", "error")
            .stderr(Stdio::inherit())
            .output()
            .unwrap();
        assert!(out.status.success(), "{args:?}");
        String::from_utf8(out.stdout)
            .unwrap()
            .lines()
            .map(|l| serde_json::from_str(l).unwrap())
            .collect()
    };
    let f = file.to_str().unwrap();
    let picture = std::env::temp_dir().join(format!("{s}.png"));
    let recorded = run(&[
        "mock",
        "--session",
        &s,
        "--size",
        "12",
        "--frames",
        "120",
        "--json",
        "--record",
        f,
        "--picture",
        picture.to_str().unwrap(),
    ]);
    // The first tangled frame was drawn.
    let png = std::fs::read(&picture).expect("the picture of the first tangled frame");
    let _ = std::fs::remove_file(&picture);
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    drop(d);
    let s2 = session("replay");
    let _d2 = Daemon::start(&s2, None);
    let replayed = run(&["replay", f, "--session", &s2, "--json"]);
    let _ = std::fs::remove_file(&file);
    assert_eq!(recorded.len(), 121);
    assert_eq!(replayed.len(), 121);
    let pairs = |v: &[serde_json::Value]| -> Vec<u64> {
        v[..120]
            .iter()
            .map(|l| l["intersecting_pairs"].as_u64().unwrap())
            .collect()
    };
    assert_eq!(pairs(&recorded), pairs(&replayed));
    assert!(
        pairs(&recorded).iter().any(|&p| p > 0),
        "the stream should tangle"
    );
    assert_eq!(replayed[120]["frames"], 120);
    assert_eq!(replayed[120]["bad"], 0);
}

/// Spawns `untangle serve` without waiting for it (a client holding the session's services makes
/// `Client::connect` succeed before the daemon is up).
fn spawn_daemon(session: &str) -> Child {
    common::ipc::spawn_serve(session, &[], "warn", Stdio::piped())
}

#[test]
fn a_daemon_killed_mid_stream_is_taken_over_by_a_restarted_one_and_the_client_resumes() {
    let s = session("restart");
    let mut d = Daemon::start(&s, None);
    let timeout = Duration::from_millis(500);
    let mut client = Client::connect(
        &s,
        ClientOptions {
            timeout,
            expected_vertices: 9,
        },
    )
    .unwrap();
    let (tris, uvs, pos) = grid();
    client.set_mesh(&tris, &uvs).unwrap();
    // SIGKILL the daemon from another thread while the client steps as fast as it can: once
    // 10 frames were answered (however slow the machine), plus a moment.
    let mut child = d.child.take().unwrap();
    let answered = std::sync::Arc::new(std::sync::atomic::AtomicU64::new(0));
    let seen = answered.clone();
    let killer = std::thread::spawn(move || {
        let deadline = Instant::now() + Duration::from_secs(30);
        while seen.load(std::sync::atomic::Ordering::SeqCst) < 10 && Instant::now() < deadline {
            std::thread::sleep(Duration::from_millis(5));
        }
        std::thread::sleep(Duration::from_millis(50));
        child.kill().unwrap();
        child.wait().unwrap();
    });
    let mut frame = 0u64;
    let failure = loop {
        frame += 1;
        let t0 = Instant::now();
        match client.step(frame, &pos) {
            Ok(a) => {
                assert!(a.is_ok(), "{}", a.reason());
                answered.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
            }
            Err(e) => break (e, t0.elapsed()),
        }
        assert!(frame < 10_000_000, "the daemon was never killed");
    };
    killer.join().unwrap();
    let answered = answered.load(std::sync::atomic::Ordering::SeqCst);
    assert!(answered >= 10, "{answered} frames answered before the kill");
    match &failure.0 {
        ClientError::Timeout { .. } => {}
        other => panic!("expected a timeout, got {other}"),
    }
    assert!(
        failure.1 < timeout + Duration::from_secs(1),
        "{:?}",
        failure.1
    );

    // A new daemon on the same session, while the client still holds every service.
    let mut restarted = spawn_daemon(&s);
    let deadline = Instant::now() + Duration::from_secs(20);
    loop {
        match client.set_mesh(&tris, &uvs) {
            Ok(()) => break,
            Err(ClientError::Timeout { .. }) if Instant::now() < deadline => {
                if let Ok(Some(status)) = restarted.try_wait() {
                    let mut err = String::new();
                    std::io::Read::read_to_string(restarted.stderr.as_mut().unwrap(), &mut err)
                        .unwrap();
                    panic!("the restarted daemon exited ({status}): {err}");
                }
            }
            Err(e) => panic!("the restarted daemon did not take over: {e}"),
        }
    }
    for f in 1..=20 {
        let a = client.step(frame + f, &pos).unwrap();
        assert!(a.is_ok(), "{}", a.reason());
    }
    let stats = client.stats().unwrap();
    assert_eq!((stats.meshes_in, stats.frames_in, stats.bad), (1, 20, 0));

    // While it lives, a second daemon on the session refuses to start (it does not steal it).
    let mut second = spawn_daemon(&s);
    let status = wait_exit(&mut second, Duration::from_secs(20)).expect("second daemon exits");
    assert!(!status.success());
    let mut err = String::new();
    std::io::Read::read_to_string(second.stderr.as_mut().unwrap(), &mut err).unwrap();
    assert!(err.contains("another daemon"), "{err}");
    // And the first keeps serving.
    assert!(client.step(frame + 21, &pos).unwrap().is_ok());
    sigterm(&restarted);
    wait_exit(&mut restarted, Duration::from_secs(10)).expect("restarted daemon stops");
}

/// Soak: a Rust client in lockstep with a daemon process (with its analysis) for 100,000 frames
/// of an 8 x 8 vertex sheet that waves without touching itself (`UNTANGLE_SOAK_FRAMES` for a
/// longer run). Every frame is answered ok with its own frame number (none lost, none skipped or
/// bad), and the daemon's resident memory stops growing after a warm-up of 10,000 frames (it
/// rises at two checkpoints of 10,000 frames at most, and by less than a quarter in all).
///
/// The bundled mock cloth is not used here: its own simulation takes ~1.3 ms a frame and it
/// crumples to ~1,000 intersecting pairs, so 100,000 of its frames take minutes. The longer run
/// with it: `untangle serve --session soak & untangle mock --session soak --size 8 --frames
/// 1000000 --json | tail -1` (its summary reports skipped and bad; `ps -o rss` the daemon).
#[test]
fn soak_every_frame_is_answered_and_the_daemon_memory_stays_flat() {
    let frames: u64 = std::env::var("UNTANGLE_SOAK_FRAMES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(100_000)
        .max(20_000);
    let warm_up = 10_000u64;
    let s = session("soak");
    let d = Daemon::start(&s, None);
    let pid = d.child.as_ref().unwrap().id();
    let n = 8u32;
    let mut tris = Vec::new();
    for j in 0..n - 1 {
        for i in 0..n - 1 {
            let a = j * n + i;
            tris.push([a, a + 1, a + n + 1]);
            tris.push([a, a + n + 1, a + n]);
        }
    }
    let nv = (n * n) as usize;
    let uvs: Vec<[f32; 2]> = (0..nv)
        .map(|k| [(k % 8) as f32 / 7.0, (k / 8) as f32 / 7.0])
        .collect();
    let mut client = Client::connect(
        &s,
        ClientOptions {
            timeout: Duration::from_secs(5),
            expected_vertices: nv,
        },
    )
    .unwrap();
    client.set_mesh(&tris, &uvs).unwrap();
    let mut pos = vec![[0.0f32; 3]; nv];
    let mut rss_warm = 0u64;
    // VmRSS every 10,000 frames after the warm-up.
    let mut rss = Vec::new();
    let t0 = Instant::now();
    for f in 0..frames {
        let phase = (f % 1000) as f32 * 0.00628;
        for (k, p) in pos.iter_mut().enumerate() {
            let (x, y) = ((k % 8) as f32, (k / 8) as f32);
            *p = [x, y, 0.2 * (x * 0.5 + phase).sin()];
        }
        let a = client.step(f, &pos).unwrap();
        assert!(a.is_ok(), "frame {f}: {}", a.reason());
        assert_eq!(a.header().frame, f, "frame {f} was not answered");
        drop(a);
        if f == warm_up {
            rss_warm = vm_rss_kib(pid);
        } else if f > warm_up && f % 10_000 == 0 {
            rss.push(vm_rss_kib(pid));
        }
    }
    let elapsed = t0.elapsed();
    let rss_end = vm_rss_kib(pid);
    rss.push(rss_end);
    let rss_max = rss.iter().copied().max().unwrap_or(0);
    let stats = client.stats().unwrap();
    eprintln!(
        "soak: {frames} frames in {elapsed:?}, daemon VmRSS {rss_warm} KiB after {warm_up} frames, \
         max {rss_max} KiB after, {rss_end} KiB at the end; stats {stats:?}"
    );
    assert_eq!(stats.meshes_in, 1);
    assert_eq!(stats.frames_in, frames, "every frame sent was received");
    assert_eq!(
        stats.answered, frames,
        "every frame received was answered ok"
    );
    assert_eq!((stats.skipped, stats.bad, stats.meshes_bad), (0, 0, 0));
    assert!(rss_warm > 0);
    // Memory that grows with the frames shows at every checkpoint (a leak of 7 bytes a frame
    // adds more than 64 KiB every 10,000 frames); a one-off allocation (a worker thread's first
    // use of its arena, a page touched late) shows at one. So the RSS may rise above its highest
    // so far, by more than 64 KiB, at two checkpoints at most, and never by a quarter in all.
    let mut highest = rss_warm;
    let mut rises = 0;
    for &r in &rss {
        if r > highest + 64 {
            rises += 1;
        }
        highest = highest.max(r);
    }
    assert!(
        rises <= 2 && rss_max * 4 <= rss_warm * 5,
        "daemon memory grows: {rss_warm} KiB after {warm_up} frames, then {rss:?} KiB"
    );
}

/// Every iceoryx2 file under /dev/shm and iceoryx2's root path (`/tmp/iceoryx2`), with its mode.
fn iceoryx2_files() -> Vec<(PathBuf, u32)> {
    use std::os::unix::fs::MetadataExt;
    fn walk(dir: &std::path::Path, out: &mut Vec<(PathBuf, u32)>) {
        let Ok(entries) = std::fs::read_dir(dir) else {
            return;
        };
        for e in entries.flatten() {
            let path = e.path();
            let Ok(meta) = std::fs::symlink_metadata(&path) else {
                continue; // removed meanwhile
            };
            if meta.is_dir() {
                walk(&path, out);
            }
            out.push((path, meta.mode()));
        }
    }
    let config = Config::global_config();
    let prefix = config.global.prefix.to_string();
    let mut out = Vec::new();
    walk(
        std::path::Path::new(&config.global.root_path().to_string()),
        &mut out,
    );
    if let Ok(entries) = std::fs::read_dir("/dev/shm") {
        for e in entries.flatten() {
            if e.file_name().to_string_lossy().starts_with(&prefix) {
                if let Ok(meta) = std::fs::symlink_metadata(e.path()) {
                    use std::os::unix::fs::MetadataExt;
                    out.push((e.path(), meta.mode()));
                }
            }
        }
    }
    out
}

#[test]
fn the_sessions_shared_memory_and_files_are_for_the_owning_user_only() {
    let before: std::collections::HashSet<PathBuf> =
        iceoryx2_files().into_iter().map(|(p, _)| p).collect();
    let s = session("perm");
    let d = Daemon::start(&s, None);
    let mut client = d.client();
    let (tris, uvs, pos) = grid();
    client.set_mesh(&tris, &uvs).unwrap();
    assert!(client.step(0, &pos).unwrap().is_ok());
    let new: Vec<(PathBuf, u32)> = iceoryx2_files()
        .into_iter()
        .filter(|(p, _)| !before.contains(p))
        .collect();
    let shm = new
        .iter()
        .filter(|(p, _)| p.starts_with("/dev/shm"))
        .count();
    assert!(
        shm >= 10,
        "the session's shared memory was not found: {new:?}"
    );
    // SAFETY: geteuid(2) has no preconditions.
    let uid = unsafe { libc::geteuid() };
    // iceoryx2's machine-wide node counter (16 bytes, no session data) is world-writable by
    // design, so that every user's nodes can draw ids from it; it is the one exception.
    let global_mgmt = Config::global_config()
        .global
        .node
        .global_mgmt_suffix
        .to_string();
    for (path, mode) in &new {
        if path.to_string_lossy().ends_with(&global_mgmt) {
            continue;
        }
        let meta = match std::fs::symlink_metadata(path) {
            Ok(m) => m,
            Err(_) => continue, // another test's file, removed meanwhile
        };
        use std::os::unix::fs::MetadataExt;
        assert_eq!(meta.uid(), uid, "{} is not ours", path.display());
        if meta.is_dir() {
            // Directories: only the owner may create or remove entries in them.
            assert_eq!(mode & 0o022, 0, "{} is {:o}", path.display(), mode & 0o777);
        } else {
            assert_eq!(mode & 0o077, 0, "{} is {:o}", path.display(), mode & 0o777);
        }
    }
}
