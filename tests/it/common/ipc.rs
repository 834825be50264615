//! Helpers for end-to-end tests against `untangle serve` processes: the binary, unique session
//! names, a daemon process stopped on drop, a small grid mesh, and a raw iceoryx2 peer that
//! publishes mesh and state samples with any header and payload.

use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};
use untangle_client::{Client, ClientOptions};
use untangle_proto::{
    answer, event, services, CorrectionsHeader, MeshHeader, ServiceNames, StateHeader, Status,
    VertexCorrection,
};

/// The `untangle` binary: `UNTANGLE_BIN` when set, else the one cargo built for this test.
pub fn bin() -> PathBuf {
    std::env::var_os("UNTANGLE_BIN")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_BIN_EXE_untangle")))
}

/// A session name unique to this process and call.
pub fn session(name: &str) -> String {
    static N: AtomicUsize = AtomicUsize::new(0);
    format!(
        "t{}-{}-{name}",
        std::process::id(),
        N.fetch_add(1, Ordering::SeqCst)
    )
}

/// Sends SIGTERM to a child not yet waited for.
pub fn sigterm(child: &Child) {
    // SAFETY: kill(2) on our own child, not yet waited for (its pid cannot have been reused).
    unsafe {
        libc::kill(child.id() as i32, libc::SIGTERM);
    }
}

/// Waits for a child to exit, at most `timeout`; kills it if it does not.
pub fn wait_exit(child: &mut Child, timeout: Duration) -> Option<std::process::ExitStatus> {
    let deadline = Instant::now() + timeout;
    while Instant::now() < deadline {
        if let Ok(Some(s)) = child.try_wait() {
            return Some(s);
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let _ = child.kill();
    let _ = child.wait();
    None
}

/// Spawns `untangle serve --session S` (and `extra` arguments) with `RUST_LOG=rust_log`, no
/// colour, its stderr to `stderr`; it does not wait for the daemon to come up.
pub fn spawn_serve(
    session: &str,
    extra: &[&std::ffi::OsStr],
    rust_log: &str,
    stderr: Stdio,
) -> Child {
    Command::new(bin())
        .args(["serve", "--session", session])
        .args(extra)
        .env("RUST_LOG", rust_log)
        .env("NO_COLOR", "1")
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(stderr)
        .spawn()
        .expect("spawn untangle serve")
}

/// Waits (at most 20 s) until a client can open the services of `session`.
pub fn wait_for_session(session: &str) {
    let deadline = Instant::now() + Duration::from_secs(20);
    loop {
        match Client::connect(session, ClientOptions::default()) {
            Ok(_) => return,
            Err(_) if Instant::now() < deadline => std::thread::sleep(Duration::from_millis(50)),
            Err(e) => panic!("daemon did not come up: {e}"),
        }
    }
}

/// A daemon process, stopped with SIGTERM when dropped.
pub struct Daemon {
    pub child: Option<Child>,
    pub session: String,
}

impl Daemon {
    /// Starts `untangle serve --session S` (with `config` as its settings file) and waits until a
    /// client can open the session's services.
    pub fn start(session: &str, config: Option<&str>) -> Daemon {
        let path = config.map(|text| {
            let path = std::env::temp_dir().join(format!("{session}.toml"));
            std::fs::write(&path, text).unwrap();
            path
        });
        let extra: Vec<&std::ffi::OsStr> = match &path {
            Some(p) => vec!["--config".as_ref(), p.as_os_str()],
            None => Vec::new(),
        };
        let d = Daemon {
            child: Some(spawn_serve(session, &extra, "warn", Stdio::null())),
            session: session.to_string(),
        };
        wait_for_session(session);
        d
    }

    /// The daemon's process id.
    pub fn pid(&self) -> u32 {
        self.child.as_ref().expect("running").id()
    }

    /// A client of the session with a 5 s answer timeout.
    pub fn client(&self) -> Client {
        Client::connect(
            &self.session,
            ClientOptions {
                timeout: Duration::from_secs(5),
                expected_vertices: 64,
            },
        )
        .unwrap()
    }

    /// Stops the daemon with SIGTERM and returns its exit status (None: it had to be killed).
    pub fn stop(&mut self) -> Option<std::process::ExitStatus> {
        let mut child = self.child.take()?;
        sigterm(&child);
        wait_exit(&mut child, Duration::from_secs(10))
    }
}

impl Drop for Daemon {
    fn drop(&mut self) {
        self.stop();
    }
}

/// Triangles, uvs and positions of a test mesh.
pub type TestMesh = (Vec<[u32; 3]>, Vec<[f32; 2]>, Vec<[f32; 3]>);

/// A 3 x 3 vertex grid in the plane z = 0: 8 triangles, per-vertex uvs.
pub fn grid() -> TestMesh {
    let mut tris = Vec::new();
    for j in 0..2u32 {
        for i in 0..2u32 {
            let a = j * 3 + i;
            tris.push([a, a + 1, a + 4]);
            tris.push([a, a + 4, a + 3]);
        }
    }
    let uvs = (0..9)
        .map(|k| [(k % 3) as f32 / 2.0, (k / 3) as f32 / 2.0])
        .collect();
    let pos = (0..9)
        .map(|k| [(k % 3) as f32, (k / 3) as f32, 0.0])
        .collect();
    (tris, uvs, pos)
}

/// The wire status name of a status code.
pub fn status_name(code: u32) -> &'static str {
    Status::from_code(code).map_or("unknown", |s| s.name())
}

/// Resident memory of process `pid` in KiB (VmRSS of /proc/PID/status).
pub fn vm_rss_kib(pid: u32) -> u64 {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).unwrap();
    status
        .lines()
        .find_map(|l| l.strip_prefix("VmRSS:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
        .expect("VmRSS in /proc/PID/status")
}

/// A raw peer's stats subscriber and the services of its answer channel it holds.
type Channel = (
    Subscriber<ipc::Service, untangle_proto::Stats, ()>,
    iceoryx2::service::port_factory::publish_subscribe::PortFactory<
        ipc::Service,
        untangle_proto::Stats,
        (),
    >,
    iceoryx2::service::port_factory::event::PortFactory<ipc::Service>,
    iceoryx2::service::port_factory::event::PortFactory<ipc::Service>,
);

/// A raw peer that writes mesh and state samples with any header and payload, and reads the
/// corrections (answers) on an answer channel of its own (client id [`RawPeer::CLIENT_ID`]
/// plus a counter; a header's `client_id` of 0 is replaced by it).
pub struct RawPeer {
    id: u32,
    mesh_pub: Publisher<ipc::Service, [u32], MeshHeader>,
    mesh_notify: Notifier<ipc::Service>,
    state_pub: Publisher<ipc::Service, [f32], StateHeader>,
    state_notify: Notifier<ipc::Service>,
    corr_sub: Subscriber<ipc::Service, [VertexCorrection], CorrectionsHeader>,
    corr_listen: Listener<ipc::Service>,
    control_notify: Notifier<ipc::Service>,
    stats_listen: Listener<ipc::Service>,
    _channel: Channel,
    _node: Node<ipc::Service>,
}

impl RawPeer {
    /// The first raw peer's client id.
    pub const CLIENT_ID: u32 = 0x5241_5700;

    /// Opens the session's services (the daemon must be up).
    pub fn open(session: &str) -> RawPeer {
        let names = ServiceNames::new(session).unwrap();
        let node = NodeBuilder::new()
            .signal_handling_mode(SignalHandlingMode::Disabled)
            .create::<ipc::Service>()
            .unwrap();
        let n = |s: &str| -> ServiceName { s.try_into().unwrap() };
        // The same builders (and QoS) as the daemon and the clients.
        let mesh = services::mesh(node.service_builder(&n(&names.mesh)))
            .open()
            .unwrap();
        let state = services::state(node.service_builder(&n(&names.state)))
            .open()
            .unwrap();
        static N: AtomicUsize = AtomicUsize::new(0);
        let id = Self::CLIENT_ID + N.fetch_add(1, Ordering::SeqCst) as u32;
        let own = names.client(id);
        let corr = services::corrections(node.service_builder(&n(&own.corrections)))
            .create()
            .unwrap();
        let stats = services::stats(node.service_builder(&n(&own.stats)))
            .create()
            .unwrap();
        let corr_ev = services::event(node.service_builder(&n(&own.corrections)))
            .create()
            .unwrap();
        let stats_ev = services::event(node.service_builder(&n(&own.stats)))
            .create()
            .unwrap();
        let ev = |s: &str| services::event(node.service_builder(&n(s))).open().unwrap();
        RawPeer {
            id,
            mesh_pub: mesh
                .publisher_builder()
                .initial_max_slice_len(64)
                .allocation_strategy(AllocationStrategy::PowerOfTwo)
                .create()
                .unwrap(),
            mesh_notify: ev(&names.mesh).notifier_builder().create().unwrap(),
            state_pub: state
                .publisher_builder()
                .initial_max_slice_len(64)
                .allocation_strategy(AllocationStrategy::PowerOfTwo)
                .create()
                .unwrap(),
            state_notify: ev(&names.state).notifier_builder().create().unwrap(),
            corr_sub: corr.subscriber_builder().create().unwrap(),
            corr_listen: corr_ev.listener_builder().create().unwrap(),
            control_notify: ev(&names.control).notifier_builder().create().unwrap(),
            stats_listen: stats_ev.listener_builder().create().unwrap(),
            _channel: (
                stats.subscriber_builder().create().unwrap(),
                stats,
                corr_ev,
                stats_ev,
            ),
            _node: node,
        }
    }

    /// Waits for the answer to the mesh of `generation` (`frame` None) or to that frame, told
    /// apart by the header's `answer` field: the whole header.
    pub fn answer_header(&self, generation: u64, frame: Option<u64>) -> CorrectionsHeader {
        let deadline = Instant::now() + Duration::from_secs(5);
        loop {
            while let Some(c) = self.corr_sub.receive().unwrap() {
                let h = *c.user_header();
                let kind = match frame {
                    None => h.answer == answer::MESH,
                    Some(f) => h.answer == answer::FRAME && h.frame == f,
                };
                if kind && h.generation == generation {
                    return h;
                }
            }
            let now = Instant::now();
            assert!(
                now < deadline,
                "no answer to generation {generation} frame {frame:?}"
            );
            let _ = self.corr_listen.timed_wait(|_| {}, deadline - now);
        }
    }

    /// This peer's counters, as the daemon keeps them for it.
    pub fn stats(&self) -> untangle_proto::Stats {
        let sub = &self._channel.0;
        while let Ok(Some(_)) = sub.receive() {}
        self.control_notify
            .notify_with_custom_event_id(EventId::new(event::STATS_REQUEST))
            .unwrap();
        let deadline = Instant::now() + Duration::from_secs(5);
        loop {
            if let Some(s) = sub.receive().unwrap() {
                return *s.payload();
            }
            let now = Instant::now();
            assert!(now < deadline, "no counters from the daemon");
            let _ = self.stats_listen.timed_wait(|_| {}, deadline - now);
        }
    }

    fn answer(&self, generation: u64, frame: Option<u64>) -> (u32, String) {
        let h = self.answer_header(generation, frame);
        (h.status, h.reason())
    }

    /// Publishes a state sample without waiting for its answer.
    pub fn publish_state(&self, mut header: StateHeader, payload: &[f32]) {
        if header.client_id == 0 {
            header.client_id = self.id;
        }
        let mut s = self.state_pub.loan_slice_uninit(payload.len()).unwrap();
        *s.user_header_mut() = header;
        s.write_from_slice(payload).send().unwrap();
        self.state_notify
            .notify_with_custom_event_id(EventId::new(event::STATE_SENT))
            .unwrap();
    }

    /// Sends a state sample and returns the status code and reason of the answer to its frame.
    pub fn send_state(&self, header: StateHeader, payload: &[f32]) -> (u32, String) {
        self.publish_state(header, payload);
        self.answer(header.generation, Some(header.frame))
    }

    /// Publishes a mesh sample without waiting for its answer.
    pub fn publish_mesh(&self, mut header: MeshHeader, payload: &[u32]) {
        if header.client_id == 0 {
            header.client_id = self.id;
        }
        let mut s = self.mesh_pub.loan_slice_uninit(payload.len()).unwrap();
        *s.user_header_mut() = header;
        s.write_from_slice(payload).send().unwrap();
        self.mesh_notify
            .notify_with_custom_event_id(EventId::new(event::MESH_SENT))
            .unwrap();
    }

    /// Sends a mesh sample and returns the status code and reason of the answer to it.
    pub fn send_mesh(&self, header: MeshHeader, payload: &[u32]) -> (u32, String) {
        self.publish_mesh(header, payload);
        self.answer(header.generation, None)
    }
}

/// The payload of a per-vertex-uv mesh sample: triangles, then uvs as f32 bits.
pub fn mesh_words(tris: &[[u32; 3]], uvs: &[[f32; 2]]) -> Vec<u32> {
    tris.iter()
        .flatten()
        .copied()
        .chain(uvs.iter().flatten().map(|x| x.to_bits()))
        .collect()
}
