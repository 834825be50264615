//! Daemon benchmark: prints a table. Run with `cargo bench --bench serve` (add `-- --quick` for
//! fewer frames).
//!
//! - iceoryx2's event wake-up latency (notifier -> listener in another thread, half a ping-pong
//!   round trip), measured in the same run as the reference;
//! - the daemon's own overhead per frame, excluding the processor: everything the daemon does for
//!   a frame from before it receives the sample until the clients are notified (receive, header
//!   checks, the corrections written into shared memory, send, notify: the `daemon_ns` of its
//!   "answered" debug event, caught here by a tracing layer) minus the processor's own time
//!   (`timing::ANALYSIS_TOTAL`), at 10k and 100k vertices; beside it the same until the
//!   corrections sample is written (the header's "daemon total", `timing::DAEMON_TOTAL`), the
//!   processor's load of the positions (`timing::LOAD`: `NullProcessor` checks them for NaN,
//!   `GiaProcessor` widens, checks and compares them with the last frame), and how often per
//!   frame the daemon's thread was preempted (its involuntary context switches: the notify wakes
//!   the client, which may take its core); the 100k analysis row once more with `parallel_load`;
//! - round trip from the client's publish to its corrections received, p50 and p99, without and
//!   with the analysis (`GiaProcessor`);
//! - the old daemon's floor for reference: a frame widened to f64 in the daemon (12 bytes read and
//!   24 written a vertex) over this machine's copy bandwidth, measured in the same run.
//!
//! The sheet moves (one step of the mock's cloth) every 10th frame, so most frames rest, as a
//! draped cloth does; `--move-every N` changes that (1: every frame moves, a falling cloth).
//!
//! With the `rerun` feature (`cargo bench --bench serve --features rerun`) the table also has the
//! daemon with its view on, writing a Rerun recording of every frame and of every 10th frame.
//!
//! Arguments: `--quick` (fewer frames); any other word keeps only the rows whose name contains it
//! (`no-analysis`, `with-analysis`, `view`).
//!
//! `-- many` prints the many-simulators table instead: 1, 8, 32 and 64 clients of a 1,024-vertex
//! drape each, and 4 of 100,489 vertices, on one daemon with the analysis, in lockstep (every
//! client publishes a frame and waits for its answer, then all go on together, as a vectorised
//! environment steps); per client the round trip p50 and p99 and the share of its frames
//! answered (the answer to that very frame, status ok), fastest and slowest client.

use iceoryx2::prelude::*;
use std::sync::Mutex;
use std::time::{Duration, Instant};
use tracing_subscriber::layer::SubscriberExt;
use tracing_subscriber::Layer;
use untangle::mock::{build_scene, percentile};
use untangle::serve::{
    serve, FrameProcessor, GiaProcessor, NullProcessor, ServeSettings, Shutdown,
};
use untangle_client::{Client, ClientOptions};
use untangle_proto::timing;

fn pct(mut v: Vec<f64>) -> (f64, f64) {
    v.sort_by(f64::total_cmp);
    (percentile(&v, 0.5), percentile(&v, 0.99))
}

/// Half the round trip of an event ping-pong between two threads, in microseconds.
fn event_wakeup_us(rounds: usize) -> (f64, f64) {
    let tag = format!("bench-ev-{}", std::process::id());
    let ping_name: ServiceName = format!("{tag}/ping").as_str().try_into().unwrap();
    let pong_name: ServiceName = format!("{tag}/pong").as_str().try_into().unwrap();
    let node = NodeBuilder::new()
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<ipc::Service>()
        .unwrap();
    let ping = node.service_builder(&ping_name).event().create().unwrap();
    let pong = node.service_builder(&pong_name).event().create().unwrap();
    let ping_notify = ping.notifier_builder().create().unwrap();
    let pong_listen = pong.listener_builder().create().unwrap();
    let (pn, qn) = (ping_name, pong_name);
    let echo = std::thread::spawn(move || {
        let node = NodeBuilder::new()
            .signal_handling_mode(SignalHandlingMode::Disabled)
            .create::<ipc::Service>()
            .unwrap();
        let ping = node.service_builder(&pn).event().open().unwrap();
        let pong = node.service_builder(&qn).event().open().unwrap();
        let listen = ping.listener_builder().create().unwrap();
        let notify = pong.notifier_builder().create().unwrap();
        for _ in 0..rounds {
            listen.blocking_wait(|_| {}).unwrap();
            notify.notify().unwrap();
        }
    });
    std::thread::sleep(Duration::from_millis(100));
    let mut v = Vec::with_capacity(rounds);
    for _ in 0..rounds {
        let t0 = Instant::now();
        ping_notify.notify().unwrap();
        pong_listen.blocking_wait(|_| {}).unwrap();
        v.push(t0.elapsed().as_secs_f64() * 1e6 / 2.0);
    }
    echo.join().unwrap();
    pct(v)
}

/// `daemon_ns` of every "answered" event, in order.
static DAEMON_NS: Mutex<Vec<u64>> = Mutex::new(Vec::new());

/// Catches the `daemon_ns` field of the daemon's "answered" events.
struct DaemonNs;

impl<S: tracing::Subscriber> Layer<S> for DaemonNs {
    fn on_event(&self, event: &tracing::Event<'_>, _: tracing_subscriber::layer::Context<'_, S>) {
        struct V(Option<u64>);
        impl tracing::field::Visit for V {
            fn record_u64(&mut self, f: &tracing::field::Field, v: u64) {
                if f.name() == "daemon_ns" {
                    self.0 = Some(v);
                }
            }
            fn record_debug(&mut self, _: &tracing::field::Field, _: &dyn std::fmt::Debug) {}
        }
        let mut v = V(None);
        event.record(&mut v);
        if let Some(ns) = v.0 {
            DAEMON_NS.lock().unwrap().push(ns);
        }
    }
}

/// Errors to stderr; the daemon's "answered" debug events (only those) to [`DaemonNs`].
fn init_tracing() {
    let answered = tracing_subscriber::filter::filter_fn(|m| {
        m.is_event() && m.fields().field("daemon_ns").is_some()
    });
    let subscriber = tracing_subscriber::registry()
        .with(
            tracing_subscriber::fmt::layer()
                .with_writer(std::io::stderr)
                .with_filter(tracing_subscriber::filter::LevelFilter::ERROR),
        )
        .with(DaemonNs.with_filter(answered));
    tracing::subscriber::set_global_default(subscriber).unwrap();
    iceoryx2_log::set_log_level(iceoryx2_log::LogLevel::Error);
}

/// Copy bandwidth (bytes read + written per second) of a `bytes`-sized buffer: the median of
/// `rounds` copies.
fn copy_bandwidth(bytes: usize, rounds: usize) -> f64 {
    let src = vec![1.0f64; bytes / 8];
    let mut dst = vec![0.0f64; bytes / 8];
    let mut v = Vec::with_capacity(rounds);
    for _ in 0..rounds {
        let t0 = Instant::now();
        dst.copy_from_slice(std::hint::black_box(&src));
        std::hint::black_box(&mut dst);
        v.push(t0.elapsed().as_secs_f64());
    }
    let (p50, _) = pct(v);
    2.0 * bytes as f64 / p50
}

struct Row {
    what: String,
    vertices: usize,
    daemon_us: (f64, f64),
    written_us: (f64, f64),
    load_us: (f64, f64),
    round_trip_us: (f64, f64),
    analysis_ms: (f64, f64),
    /// Times per frame the daemon's thread was preempted (involuntary context switches).
    preempted: f64,
    /// With the view: frames it logged without their cloth and paths (it was behind).
    view_dropped: Option<u64>,
}

/// Involuntary context switches of thread `tid` of this process so far.
fn preemptions(tid: i32) -> i64 {
    let status = std::fs::read_to_string(format!("/proc/self/task/{tid}/status")).unwrap();
    status
        .lines()
        .find_map(|l| l.strip_prefix("nonvoluntary_ctxt_switches:"))
        .and_then(|v| v.trim().parse().ok())
        .unwrap()
}

fn run_frames(
    what: &str,
    side: usize,
    frames: usize,
    move_every: u64,
    processor: Box<dyn FrameProcessor>,
) -> Row {
    let session = format!(
        "bench-{}-{side}-{}",
        std::process::id(),
        what.replace([' ', ','], "-")
    );
    let shutdown = Shutdown::new();
    let flag = shutdown.clone();
    let name = session.clone();
    let n = side * side;
    let (tid_tx, tid_rx) = std::sync::mpsc::channel();
    let daemon = std::thread::spawn(move || {
        // SAFETY: gettid has no preconditions; it only returns the calling thread's id.
        let tid = unsafe { libc::gettid() };
        tid_tx.send(tid).unwrap();
        let mut p = processor;
        let settings = ServeSettings {
            expected_vertices: n,
            ..ServeSettings::default()
        };
        serve(&name, &settings, p.as_mut(), &flag).unwrap()
    });
    let mut scene = build_scene("drape", side).unwrap();
    let deadline = Instant::now() + Duration::from_secs(20);
    let mut client = loop {
        let opts = ClientOptions {
            timeout: Duration::from_secs(30),
            expected_vertices: n,
        };
        match Client::connect(&session, opts) {
            Ok(c) => break c,
            Err(_) if Instant::now() < deadline => std::thread::sleep(Duration::from_millis(20)),
            Err(e) => panic!("{e}"),
        }
    };
    client.set_mesh(&scene.triangles, &scene.uvs).unwrap();
    let tid = tid_rx.recv().unwrap();
    let mut preempted = 0;
    {
        let mut d = DAEMON_NS.lock().unwrap();
        d.clear();
        d.reserve(frames);
    }
    let (mut daemon_us, mut rtt_us, mut analysis_ms) = (vec![], vec![], vec![]);
    let (mut written_us, mut load_us) = (vec![], vec![]);
    for f in 0..frames as u64 {
        let t0 = Instant::now();
        let a = client.step(f, &scene.cloth.positions).unwrap();
        assert!(a.is_ok(), "{}", a.reason());
        let rtt = (a.received_at() - t0).as_secs_f64() * 1e6;
        if f == 4 {
            preempted = -preemptions(tid);
        }
        if f >= 5 {
            rtt_us.push(rtt);
            let t = a.header().timings_ms;
            let (analysis, written) = (t[timing::ANALYSIS_TOTAL], t[timing::DAEMON_TOTAL]);
            analysis_ms.push(analysis as f64);
            load_us.push(t[timing::LOAD] as f64 * 1e3);
            written_us.push(((written - analysis) as f64 * 1e3).max(0.0));
        }
        drop(a);
        if f % move_every == 0 {
            scene.cloth.step(None);
        }
    }
    preempted += preemptions(tid);
    drop(client);
    shutdown.trigger();
    daemon.join().unwrap();
    let ns = std::mem::take(&mut *DAEMON_NS.lock().unwrap());
    assert_eq!(ns.len(), frames, "one answered event per frame");
    for (&ns, &a) in ns[5..].iter().zip(&analysis_ms) {
        daemon_us.push((ns as f64 * 1e-3 - a * 1e3).max(0.0));
    }
    Row {
        what: what.to_string(),
        vertices: n,
        daemon_us: pct(daemon_us),
        written_us: pct(written_us),
        load_us: pct(load_us),
        round_trip_us: pct(rtt_us),
        analysis_ms: pct(analysis_ms),
        preempted: preempted as f64 / (frames - 5) as f64,
        view_dropped: None,
    }
}

/// What one client of the many-clients table saw.
struct ClientRun {
    rtt_us: (f64, f64),
    answered: usize,
}

/// `clients` simulators of a `side` x `side` drape each on one daemon (with the analysis), in
/// lockstep for `frames` frames.
fn run_many(clients: usize, side: usize, frames: usize) -> Vec<ClientRun> {
    let session = format!("bench-many-{}-{clients}-{side}", std::process::id());
    let shutdown = Shutdown::new();
    let flag = shutdown.clone();
    let name = session.clone();
    let n = side * side;
    let daemon = std::thread::spawn(move || {
        let settings = ServeSettings {
            expected_vertices: n,
            ..ServeSettings::default()
        };
        serve(&name, &settings, &mut GiaProcessor::default(), &flag).unwrap()
    });
    let barrier = std::sync::Arc::new(std::sync::Barrier::new(clients));
    let threads: Vec<_> = (0..clients)
        .map(|_| {
            let session = session.clone();
            let barrier = barrier.clone();
            std::thread::spawn(move || {
                let mut scene = build_scene("drape", side).unwrap();
                let deadline = Instant::now() + Duration::from_secs(20);
                let opts = ClientOptions {
                    timeout: Duration::from_secs(5),
                    expected_vertices: n,
                };
                let mut client = loop {
                    match Client::connect(&session, opts.clone()) {
                        Ok(c) => break c,
                        Err(_) if Instant::now() < deadline => {
                            std::thread::sleep(Duration::from_millis(20))
                        }
                        Err(e) => panic!("{e}"),
                    }
                };
                client.set_mesh(&scene.triangles, &scene.uvs).unwrap();
                let (mut rtt, mut answered) = (Vec::with_capacity(frames), 0);
                barrier.wait();
                for f in 0..frames as u64 {
                    let t0 = Instant::now();
                    if let Ok(a) = client.step(f, &scene.cloth.positions) {
                        if a.is_ok() && a.header().frame == f {
                            answered += 1;
                            rtt.push((a.received_at() - t0).as_secs_f64() * 1e6);
                        }
                    }
                    if f % 10 == 0 {
                        scene.cloth.step(None);
                    }
                    barrier.wait();
                }
                ClientRun {
                    rtt_us: pct(rtt),
                    answered,
                }
            })
        })
        .collect();
    let runs = threads.into_iter().map(|t| t.join().unwrap()).collect();
    shutdown.trigger();
    daemon.join().unwrap();
    runs
}

/// The many-clients table.
fn many(quick: bool) {
    println!("| clients | vertices each | frames each | answered per client, fewest / most | round trip p50, fastest / slowest client (ms) | round trip p99, fastest / slowest client (ms) | slowest p99 / fastest p99 |");
    println!("|---|---|---|---|---|---|---|");
    for (clients, side, frames) in [
        (1, 32, 300),
        (8, 32, 300),
        (32, 32, 300),
        (64, 32, 300),
        (4, 317, 100),
    ] {
        let frames = if quick { frames / 5 } else { frames };
        let runs = run_many(clients, side, frames);
        let fold = |f: &dyn Fn(&ClientRun) -> f64| {
            runs.iter()
                .map(f)
                .fold((f64::INFINITY, 0.0f64), |(lo, hi), v| {
                    (lo.min(v), hi.max(v))
                })
        };
        let (a_lo, a_hi) = fold(&|r| r.answered as f64);
        let (p50_lo, p50_hi) = fold(&|r| r.rtt_us.0 / 1e3);
        let (p99_lo, p99_hi) = fold(&|r| r.rtt_us.1 / 1e3);
        println!(
            "| {clients} | {} | {frames} | {a_lo:.0} ({:.0}%) / {a_hi:.0} | {p50_lo:.2} / {p50_hi:.2} | {p99_lo:.2} / {p99_hi:.2} | {:.2} |",
            side * side,
            100.0 * a_lo / frames as f64,
            p99_hi / p99_lo
        );
    }
}

fn main() {
    let args: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| a != "--bench")
        .collect();
    let quick = args.iter().any(|a| a == "--quick");
    if args.iter().any(|a| a == "many") {
        init_tracing();
        many(quick);
        return;
    }
    let move_every: u64 = args
        .iter()
        .position(|a| a == "--move-every")
        .and_then(|i| args.get(i + 1))
        .map_or(10, |n| n.parse().expect("--move-every takes a number"))
        .max(1);
    let filters: Vec<&String> = args
        .iter()
        .enumerate()
        .filter(|(i, a)| !a.starts_with("--") && (*i == 0 || args[i - 1] != "--move-every"))
        .map(|(_, a)| a)
        .collect();
    let keep = |what: &str| {
        let name = what.replace([' ', ','], "-");
        filters.is_empty() || filters.iter().any(|f| name.contains(f.as_str()))
    };
    let frames = if quick { 60 } else { 300 };
    init_tracing();
    let (ev50, ev99) = event_wakeup_us(if quick { 500 } else { 5000 });
    let mut rows = vec![];
    // (name, side, analysis, parallel_load, view every Nth frame (0: no view)): the
    // parallel-load row is the same daemon with `parallel_load` on, the view rows the same
    // daemon writing a Rerun recording (built with the `rerun` feature), for comparison in the
    // same run.
    let view_file = std::env::temp_dir().join(format!("untangle-bench-{}.rrd", std::process::id()));
    for (what, side, analysis, par, view) in [
        ("no analysis", 100, false, false, 0),
        ("no analysis", 317, false, false, 0),
        ("with analysis", 100, true, false, 0),
        ("with analysis", 317, true, false, 0),
        ("with analysis, parallel load", 317, true, true, 0),
        ("with analysis, view every frame", 100, true, false, 1),
        ("with analysis, view every frame", 317, true, false, 1),
        ("with analysis, view every 10th frame", 317, true, false, 10),
    ] {
        if !keep(what) || (view > 0 && !cfg!(feature = "rerun")) {
            continue;
        }
        let viewer = (view > 0).then(|| {
            let args = untangle::view::ViewArgs {
                rerun: Some(view_file.clone()),
                rerun_every: view,
                ..Default::default()
            };
            untangle::view::Viewer::open(&args).unwrap().unwrap()
        });
        let processor: Box<dyn FrameProcessor> = match (&viewer, analysis) {
            (_, false) => Box::new(NullProcessor::default()),
            (Some(v), true) => v.wrap(
                GiaProcessor::default(),
                "client",
                untangle::view::Delivery::DropWhenBehind,
            ),
            (None, true) => Box::new(GiaProcessor::default().with_parallel_load(par)),
        };
        let mut row = run_frames(what, side, frames, move_every, processor);
        if let Some(v) = viewer {
            // What the view had to leave out to keep up (the daemon never waits for it).
            v.flush();
            row.view_dropped = Some(v.dropped_frames());
        }
        rows.push(row);
    }
    let _ = std::fs::remove_file(&view_file);
    if !cfg!(feature = "rerun") {
        println!("(built without the `rerun` feature: no view rows)");
    }
    println!(
        "iceoryx2 event wake-up (one way, thread to thread): p50 {ev50:.1} us, p99 {ev99:.1} us"
    );
    println!("the sheet moves every {move_every} frame(s)");
    // The old daemon's floor: a frame of n vertices read as f32 (12 n bytes), written as f64 (24 n).
    let n_big = 317 * 317;
    let touched = 36 * n_big;
    let bw = copy_bandwidth(24 * n_big, if quick { 100 } else { 500 });
    println!(
        "for reference, widening a frame to f64 in the daemon (as before) at {n_big} vertices: \
         {:.2} MB touched / copy bandwidth {:.1} GB/s (median copy of {:.1} MB, same run) = {:.0} us",
        touched as f64 / 1e6,
        bw / 1e9,
        24.0 * n_big as f64 / 1e6,
        touched as f64 / bw * 1e6
    );
    println!();
    println!("| frames of | vertices | daemon overhead p50 / p99 (us) | of it: until the sample is written p50 / p99 (us) | the processor's load p50 / p99 (us) | daemon preempted per frame | round trip p50 / p99 (us) | analysis p50 / p99 (ms) | view: frames without their cloth |");
    println!("|---|---|---|---|---|---|---|---|---|");
    for r in &rows {
        println!(
            "| {} | {} | {:.0} / {:.0} | {:.0} / {:.0} | {:.0} / {:.0} | {:.2} | {:.0} / {:.0} | {:.2} / {:.2} | {} |",
            r.what,
            r.vertices,
            r.daemon_us.0,
            r.daemon_us.1,
            r.written_us.0,
            r.written_us.1,
            r.load_us.0,
            r.load_us.1,
            r.preempted,
            r.round_trip_us.0,
            r.round_trip_us.1,
            r.analysis_ms.0,
            r.analysis_ms.1,
            r.view_dropped
                .map_or("-".to_string(), |n| format!("{n} of {frames}"))
        );
    }
}
