//! Issue 6, point 3, for the C client: a C program (`tests/restart_client.c`, built with the
//! system C compiler against the static library) steps a sheet against a real `untangle serve`
//! process; the daemon is killed with SIGKILL mid-stream. The C client must get
//! `UNTANGLE_ERR_TIMEOUT` within its timeout (never hang), and after a new daemon starts on the
//! same session it resumes by sending its mesh again, and its next 20 frames are answered ok.
//!
//! The daemon binary is found as `common::daemon_bin` says.

mod common;

use common::{build_c_program, session, spawn_daemon, stop, wait_ready};
use std::io::{BufRead, BufReader};
use std::process::{ChildStdout, Command, Stdio};
use std::sync::mpsc;
use std::time::Duration;

/// The C program's stdout lines, read on a thread, so each wait is bounded.
fn lines(out: ChildStdout) -> mpsc::Receiver<String> {
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        for line in BufReader::new(out).lines() {
            let Ok(line) = line else { break };
            if tx.send(line).is_err() {
                break;
            }
        }
    });
    rx
}

fn next_line(rx: &mpsc::Receiver<String>, within: Duration, what: &str) -> String {
    rx.recv_timeout(within)
        .unwrap_or_else(|e| panic!("no `{what}` line from the C client within {within:?}: {e}"))
}

#[test]
fn a_c_client_times_out_when_the_daemon_is_killed_and_resumes_after_a_restart() {
    let exe = build_c_program("tests/restart_client.c", "restart");

    let session = session("sigkill");
    let mut first = spawn_daemon(&session);
    wait_ready(&session, &mut first);
    let timeout_s = 0.5;
    let mut client = Command::new(&exe)
        .args([&session, &timeout_s.to_string()])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let rx = lines(client.stdout.take().unwrap());
    assert_eq!(
        next_line(&rx, Duration::from_secs(20), "stepping"),
        "stepping"
    );

    // SIGKILL: no cleanup of any kind by the daemon.
    first.kill().unwrap();
    first.wait().unwrap();
    let line = next_line(&rx, Duration::from_secs(5), "timeout");
    let words: Vec<&str> = line.split_whitespace().collect();
    assert_eq!(words.first(), Some(&"timeout"), "{line}");
    let took_ms: f64 = words[2].parse().unwrap();
    assert!(
        took_ms < timeout_s * 1e3 + 1000.0,
        "the failed step took {took_ms} ms for a {timeout_s} s timeout"
    );

    // A new daemon on the same session; the C client sends its mesh again and carries on.
    let second = spawn_daemon(&session);
    let resumed = next_line(&rx, Duration::from_secs(30), "resumed");
    assert!(resumed.starts_with("resumed "), "{resumed}");
    assert_eq!(next_line(&rx, Duration::from_secs(10), "done"), "done 20");
    let status = client.wait().unwrap();
    let mut err = String::new();
    std::io::Read::read_to_string(client.stderr.as_mut().unwrap(), &mut err).unwrap();
    assert!(status.success(), "the C client failed ({status}): {err}");

    // The C client checked each of its 20 answers after the restart was its own frame, status
    // ok. The new daemon serves another client beside it, with counters of its own.
    let mut rust = untangle_client::Client::connect(
        &session,
        untangle_client::ClientOptions {
            timeout: Duration::from_secs(5),
            expected_vertices: 36,
        },
    )
    .unwrap();
    let tris = [[0u32, 1, 2]];
    let uvs = [[0.0f32, 0.0], [1.0, 0.0], [0.0, 1.0]];
    rust.set_mesh(&tris, &uvs).unwrap();
    let answer = rust
        .step(0, &[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
        .unwrap();
    assert!(answer.is_ok(), "{}", answer.reason());
    drop(answer);
    let stats = rust.stats().unwrap();
    assert_eq!(
        (stats.meshes_in, stats.answered, stats.bad),
        (1, 1, 0),
        "{stats:?}"
    );
    drop(rust);
    stop(second);
    let _ = std::fs::remove_file(&exe);
}
