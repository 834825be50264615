//! One daemon, many simulators: 64 clients on one session each get their own answers, and a
//! client killed among them disturbs no other and has its state freed.

use crate::common;

use common::ipc::{session, sigterm, wait_exit};
use std::io::{BufRead, BufReader, Read};
use std::process::{Child, Command, Stdio};
use std::sync::{Arc, Barrier};
use std::time::{Duration, Instant};
use untangle_client::{Client, ClientOptions};

const CLIENTS: usize = 64;
const FRAMES: u64 = 20;

/// An `n` x 3 vertex grid (its vertex count tells the clients apart), slightly bent so the
/// analysis has something to do.
fn strip(n: u32) -> common::ipc::TestMesh {
    let mut tris = Vec::new();
    for j in 0..2u32 {
        for i in 0..n - 1 {
            let a = j * n + i;
            tris.push([a, a + 1, a + n + 1]);
            tris.push([a, a + n + 1, a + n]);
        }
    }
    let nv = 3 * n;
    let uvs = (0..nv)
        .map(|k| [(k % n) as f32 / (n - 1) as f32, (k / n) as f32 / 2.0])
        .collect();
    let pos = (0..nv)
        .map(|k| {
            let x = (k % n) as f32;
            [x, (k / n) as f32, 0.05 * x.sin()]
        })
        .collect();
    (tris, uvs, pos)
}

/// `untangle serve` with its log (info) going to a file, which `log()` reads.
struct LoggedDaemon {
    child: Option<Child>,
    log: std::path::PathBuf,
}

impl LoggedDaemon {
    fn start(session: &str) -> LoggedDaemon {
        let log = std::env::temp_dir().join(format!("{session}.log"));
        let file = std::fs::File::create(&log).unwrap();
        let child = common::ipc::spawn_serve(session, &[], "info", file.into());
        common::ipc::wait_for_session(session);
        LoggedDaemon {
            child: Some(child),
            log,
        }
    }

    fn log(&self) -> String {
        let mut s = String::new();
        if let Ok(mut f) = std::fs::File::open(&self.log) {
            let _ = f.read_to_string(&mut s);
        }
        s
    }
}

impl Drop for LoggedDaemon {
    fn drop(&mut self) {
        if let Some(mut child) = self.child.take() {
            sigterm(&child);
            wait_exit(&mut child, Duration::from_secs(10));
        }
        let _ = std::fs::remove_file(&self.log);
    }
}

fn options() -> ClientOptions {
    ClientOptions {
        timeout: Duration::from_secs(10),
        expected_vertices: 256,
    }
}

/// One simulator: its own mesh (`n` x 3 vertices), `FRAMES` frames in lockstep with the others
/// (`barrier` between frames); checks every answer is its own. Returns its client id.
fn simulate(session: &str, n: u32, barrier: &Barrier, after: impl Fn(u64)) -> u32 {
    let (tris, uvs, mut pos) = strip(n);
    let nv = pos.len();
    let mut client = Client::connect(session, options()).expect("connect");
    client.set_mesh(&tris, &uvs).expect("mesh accepted");
    let generation = client.generation().unwrap();
    barrier.wait();
    for frame in 0..FRAMES {
        for p in &mut pos {
            p[2] += 0.001;
        }
        let answer = client.step(frame, &pos).expect("answered");
        assert!(answer.is_ok(), "client {n}: {}", answer.reason());
        let h = answer.header();
        assert_eq!(
            h.generation, generation,
            "client {n}: another mesh's answer"
        );
        assert_eq!(h.frame, frame, "client {n}: another frame's answer");
        assert_eq!(
            answer.corrections().len(),
            nv,
            "client {n}: another mesh's size"
        );
        drop(answer);
        after(frame);
        barrier.wait();
    }
    let stats = client.stats().expect("counters");
    assert_eq!(
        stats.generation, generation,
        "client {n}: another client's counters"
    );
    assert_eq!(stats.answered, FRAMES, "client {n}: {stats:?}");
    assert_eq!(stats.frame, FRAMES - 1);
    client.client_id()
}

#[test]
fn sixty_four_clients_on_one_daemon_each_get_their_own_answers() {
    let s = session("many");
    let d = LoggedDaemon::start(&s);
    let barrier = Arc::new(Barrier::new(CLIENTS));
    let threads: Vec<_> = (0..CLIENTS as u32)
        .map(|i| {
            let s = s.clone();
            let barrier = barrier.clone();
            std::thread::spawn(move || simulate(&s, 3 + i, &barrier, |_| {}))
        })
        .collect();
    let mut ids: Vec<u32> = threads.into_iter().map(|t| t.join().unwrap()).collect();
    ids.sort_unstable();
    ids.dedup();
    assert_eq!(ids.len(), CLIENTS, "two clients shared an id");
    let log = d.log();
    assert!(log.matches("client joined").count() >= CLIENTS, "{log}");
}

/// The child side of the test below: a client that steps until it is killed, printing its client
/// id and then a line per frame.
#[test]
fn child_client_that_runs_until_killed() {
    let Ok(s) = std::env::var("UNTANGLE_TEST_CHILD_SESSION") else {
        return;
    };
    let (tris, uvs, pos) = strip(50);
    let mut client = Client::connect(&s, options()).expect("connect");
    client.set_mesh(&tris, &uvs).expect("mesh accepted");
    println!("client {:08x}", client.client_id());
    for frame in 0.. {
        let answer = client.step(frame, &pos).expect("answered");
        assert!(answer.is_ok());
        println!("frame {frame}");
    }
}

#[test]
fn a_client_killed_among_sixty_four_disturbs_no_other_and_is_freed() {
    let s = session("killed");
    let d = LoggedDaemon::start(&s);
    let mut child = Command::new(std::env::current_exe().unwrap())
        .args([
            "--exact",
            "serve_many::child_client_that_runs_until_killed",
            "--nocapture",
            "--test-threads",
            "1",
        ])
        .env("UNTANGLE_TEST_CHILD_SESSION", &s)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let mut lines = BufReader::new(child.stdout.take().unwrap()).lines();
    let id = loop {
        let line = lines.next().expect("the child prints its id").unwrap();
        // (The test harness's "test NAME ... " may precede it on the line.)
        if let Some((_, id)) = line.rsplit_once("client ") {
            break id.trim().to_string();
        }
    };
    // It is being answered.
    let mut frames = 0;
    while frames < 5 {
        let line = lines.next().expect("the child steps").unwrap();
        frames += usize::from(line.starts_with("frame "));
    }
    let barrier = Arc::new(Barrier::new(CLIENTS - 1));
    let child = Arc::new(std::sync::Mutex::new(Some(child)));
    let threads: Vec<_> = (0..CLIENTS as u32 - 1)
        .map(|i| {
            let s = s.clone();
            let barrier = barrier.clone();
            let child = child.clone();
            std::thread::spawn(move || {
                // The first simulator kills the child mid-run (SIGKILL: no cleanup at all).
                let kill = |frame: u64| {
                    if i == 0 && frame == FRAMES / 2 {
                        if let Some(mut c) = child.lock().unwrap().take() {
                            c.kill().unwrap();
                            c.wait().unwrap();
                        }
                    }
                };
                simulate(&s, 3 + i, &barrier, kill)
            })
        })
        .collect();
    for t in threads {
        t.join().unwrap();
    }
    assert!(child.lock().unwrap().is_none(), "the child was not killed");
    // The daemon finds the dead client at its next housekeeping and frees its state.
    let deadline = Instant::now() + Duration::from_secs(10);
    let gone = format!("client=\"{id}\"");
    loop {
        let log = d.log();
        if log
            .lines()
            .any(|l| l.contains("client left: its state is freed") && l.contains(&gone))
        {
            break;
        }
        assert!(
            Instant::now() < deadline,
            "the daemon kept the killed client {id}:\n{log}"
        );
        std::thread::sleep(Duration::from_millis(100));
    }
}

#[test]
fn a_client_beyond_max_clients_is_answered_too_many_clients() {
    use untangle_client::ClientError;
    let s = session("full");
    let d = common::ipc::Daemon::start(&s, Some("max_clients = 2\n"));
    let (tris, uvs, pos) = strip(4);
    let mut served: Vec<Client> = (0..2).map(|_| d.client()).collect();
    for c in &mut served {
        c.set_mesh(&tris, &uvs).unwrap();
    }
    let mut third = d.client();
    match third.set_mesh(&tris, &uvs) {
        Err(ClientError::MeshRejected { status, reason }) => {
            assert_eq!(status, "too_many_clients", "{reason}");
            assert!(reason.contains("most clients (2)"), "{reason}");
        }
        other => panic!("the third client was not turned away: {other:?}"),
    }
    // The two served are undisturbed; once one leaves, the third is served.
    assert!(served[0].step(0, &pos).unwrap().is_ok());
    drop(served.remove(1));
    let deadline = Instant::now() + Duration::from_secs(10);
    loop {
        match third.set_mesh(&tris, &uvs) {
            Ok(()) => break,
            Err(ClientError::MeshRejected { status, .. }) if status == "too_many_clients" => {
                assert!(
                    Instant::now() < deadline,
                    "the left client's place was not freed"
                );
                std::thread::sleep(Duration::from_millis(100));
            }
            Err(e) => panic!("{e}"),
        }
    }
    assert!(third.step(0, &pos).unwrap().is_ok());
}
