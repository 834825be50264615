//! Daemon benchmark: prints a table. Run with `cargo bench --bench serve` (add `-- --quick` for
//! fewer frames).
//!
//! - iceoryx2's event wake-up latency (notifier -> listener in another thread, half a ping-pong
//!   round trip), measured in the same run as the reference;
//! - the daemon's own overhead per frame, excluding the analysis (`NullProcessor`): the
//!   corrections header's "daemon total" (receive to publish: validation, f32 -> f64 load,
//!   corrections written into shared memory), at 10k and 100k vertices;
//! - round trip from the client's publish to its corrections received, p50 and p99, without and
//!   with the analysis (`GiaProcessor`).

use iceoryx2::prelude::*;
use std::time::{Duration, Instant};
use untangle::mock::{build_scene, percentile};
use untangle::serve::{
    serve, FrameProcessor, GiaProcessor, NullProcessor, ServeSettings, Shutdown,
};
use untangle_client::{Client, ClientOptions};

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

struct Row {
    what: String,
    vertices: usize,
    daemon_us: (f64, f64),
    round_trip_us: (f64, f64),
    analysis_ms: (f64, f64),
}

fn run_frames<P: FrameProcessor + Send + 'static>(
    what: &str,
    side: usize,
    frames: usize,
    processor: P,
) -> Row {
    let session = format!(
        "bench-{}-{side}-{}",
        std::process::id(),
        what.replace(' ', "-")
    );
    let shutdown = Shutdown::new();
    let flag = shutdown.clone();
    let name = session.clone();
    let n = side * side;
    let daemon = std::thread::spawn(move || {
        let mut p = processor;
        let settings = ServeSettings {
            expected_vertices: n,
            ..ServeSettings::default()
        };
        serve(&name, &settings, &mut p, &flag).unwrap()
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
    let (mut daemon_us, mut rtt_us, mut analysis_ms) = (vec![], vec![], vec![]);
    for f in 0..frames as u64 {
        let t0 = Instant::now();
        let a = client.step(f, &scene.cloth.positions).unwrap();
        assert!(a.is_ok(), "{}", a.reason());
        let rtt = (a.received_at() - t0).as_secs_f64() * 1e6;
        if f >= 5 {
            rtt_us.push(rtt);
            daemon_us.push(a.header().timings_ms[7] as f64 * 1e3);
            analysis_ms.push(a.header().timings_ms[6] as f64);
        }
        drop(a);
        if f % 10 == 0 {
            scene.cloth.step(None);
        }
    }
    drop(client);
    shutdown.trigger();
    daemon.join().unwrap();
    Row {
        what: what.to_string(),
        vertices: n,
        daemon_us: pct(daemon_us),
        round_trip_us: pct(rtt_us),
        analysis_ms: pct(analysis_ms),
    }
}

fn main() {
    let quick = std::env::args().any(|a| a == "--quick");
    let frames = if quick { 60 } else { 300 };
    untangle::serve::init_tracing("error");
    let (ev50, ev99) = event_wakeup_us(if quick { 500 } else { 5000 });
    let rows = [
        run_frames("no analysis", 100, frames, NullProcessor::default()),
        run_frames("no analysis", 317, frames, NullProcessor::default()),
        run_frames("with analysis", 100, frames, GiaProcessor::default()),
        run_frames("with analysis", 317, frames, GiaProcessor::default()),
    ];
    println!(
        "iceoryx2 event wake-up (one way, thread to thread): p50 {ev50:.1} us, p99 {ev99:.1} us"
    );
    println!();
    println!("| frames of | vertices | daemon overhead p50 / p99 (us) | round trip p50 / p99 (us) | analysis p50 / p99 (ms) |");
    println!("|---|---|---|---|---|");
    for r in &rows {
        println!(
            "| {} | {} | {:.0} / {:.0} | {:.0} / {:.0} | {:.2} / {:.2} |",
            r.what,
            r.vertices,
            r.daemon_us.0,
            r.daemon_us.1,
            r.round_trip_us.0,
            r.round_trip_us.1,
            r.analysis_ms.0,
            r.analysis_ms.1
        );
    }
}
