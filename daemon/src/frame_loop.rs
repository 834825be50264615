//! The daemon's loop: wait in a WaitSet on the mesh, state and control events and a housekeeping
//! interval; answer each client's meshes and its newest frame; publish counters on request;
//! clean up dead nodes and the clients that went away.
//!
//! Many clients share the session. Each announces its id in its mesh and frames
//! (`MeshHeader::client_id`) and has its own answer channel, its own mesh, processor, counters
//! and motion bookkeeping (a [`Client`]), created when it first shows up and dropped when it no
//! longer reads its answers (it closed its client, or its process died and its node was
//! cleaned up). Every time the daemon wakes it takes every frame waiting, keeps each client's
//! newest, and runs those frames, one per client, together on the rayon pool, publishing each
//! answer as it is ready: every client with a frame waiting gets its newest frame answered in
//! every round, so none starves.

use crate::counters::Counters;
use crate::ports::{ipc_err, ClientPorts, DaemonPorts};
use crate::process::{FrameOutput, FrameProcessor};
use crate::session::MeshState;
use crate::settings::ServeSettings;
use crate::shutdown::Shutdown;
use crate::validate_frame::{check_state, FrameError};
use crate::write_corrections::CorrectionsWriter;
use crate::ServeError;
use iceoryx2::prelude::*;
use iceoryx2::sample::Sample;
use iceoryx2::waitset::WaitSetRunResult;
use rustc_hash::FxHashMap;
use std::time::{Duration, Instant};
use tracing::{debug, info, info_span, warn};
use untangle_proto::{
    answer, event, qos, timing, CorrectionsHeader, ServiceNames, StateHeader, Status,
    MESH_ACK_FRAME,
};

/// How long a client whose answer channel could not be used is not looked at again (its frames
/// are dropped meanwhile), and how long a client turned away (too many clients) keeps the
/// channel its refusal was sent on.
const RETRY_AFTER: Duration = Duration::from_secs(1);

/// What of a client runs on a worker thread for one frame: its processor and mesh.
struct Work {
    processor: Box<dyn FrameProcessor>,
    held: Option<MeshState>,
    /// The sequence number of the last frame processed without error (the closed loop measures
    /// motion between consecutive frames only).
    last_processed: Option<u32>,
    /// The last frame's output, copied out of the processor.
    out: FrameOutput,
}

/// One client of the session.
struct Client {
    id: u32,
    ports: ClientPorts,
    writer: CorrectionsWriter,
    /// `None` only while a worker runs this client's frame.
    work: Option<Box<Work>>,
    counters: Counters,
    last_frame: u64,
    /// The last sequence number received for the held generation, to count samples that were
    /// overwritten in the subscriber buffer (never received) as skipped; 0 until the first
    /// (a generation's frames are numbered from 1).
    last_seen: u32,
    /// When the sample numbered `last_seen` was received (or the mesh accepted).
    last_seen_at: Instant,
}

impl Client {
    fn generation(&self) -> Option<u64> {
        self.work
            .as_ref()
            .and_then(|w| w.held.as_ref())
            .map(|s| s.generation)
    }
}

type StateSample = Sample<ipc::Service, [f32], StateHeader>;

/// A client's newest frame, waiting to be processed.
struct Pending {
    client: usize,
    sample: StateSample,
    header: StateHeader,
}

/// Where a sample from client id `id` goes.
enum Route {
    Client(usize),
    /// Over `max_clients`: answered `too_many_clients` on this channel.
    TurnedAway(usize),
    /// No usable answer channel: dropped.
    Nowhere,
}

/// A running daemon's state (everything but the WaitSet and its listeners).
struct Daemon<'p> {
    settings: ServeSettings,
    names: ServiceNames,
    ports: DaemonPorts,
    node: Node<ipc::Service>,
    model: &'p mut dyn FrameProcessor,
    clients: Vec<Client>,
    /// Where the next round starts among the clients (round robin).
    next_first: usize,
    /// Clients whose channel could not be used, and when that was found.
    unusable: FxHashMap<u32, Instant>,
    /// Clients turned away, with the channel their refusals go to and when last used.
    turned_away: Vec<(u32, ClientPorts, CorrectionsWriter, Instant)>,
    /// The counters of clients that went away, and the daemon's own (`dead_nodes_cleaned`,
    /// samples without a usable channel).
    retired: Counters,
    started: Instant,
    last_log: Instant,
    logged: Counters,
}

/// What woke the loop.
#[derive(Default)]
struct Woken {
    mesh: bool,
    state: bool,
    control: bool,
    tick: bool,
}

/// Serves session `session` until `shutdown` is triggered or SIGINT/SIGTERM arrives; returns the
/// final counters, summed over all clients. `processor` is the model of every client's own
/// processor ([`FrameProcessor::new_client`]).
pub fn serve(
    session: &str,
    settings: &ServeSettings,
    processor: &mut dyn FrameProcessor,
    shutdown: &Shutdown,
) -> Result<Counters, ServeError> {
    let names = ServiceNames::new(session)?;
    let node_name =
        NodeName::new(untangle_proto::services::DAEMON_NODE_NAME).map_err(ipc_err("node name"))?;
    let node = NodeBuilder::new()
        .name(&node_name)
        .signal_handling_mode(SignalHandlingMode::HandleTerminationRequests)
        .create::<ipc::Service>()
        .map_err(ipc_err("create node"))?;
    // Remove what dead daemons and clients left behind before creating our services.
    let cleaned = node.try_cleanup_dead_nodes();
    let mut settings = settings.clone();
    if settings.max_clients > qos::MAX_CLIENTS {
        warn!(
            max_clients = settings.max_clients,
            "max_clients is above the protocol's {}: serving at most that many",
            qos::MAX_CLIENTS
        );
        settings.max_clients = qos::MAX_CLIENTS;
    }
    let (listeners, ports) = DaemonPorts::create(&node, &names, settings.max_clients)?;
    let waitset = WaitSetBuilder::new()
        .signal_handling_mode(SignalHandlingMode::HandleTerminationRequests)
        .create::<ipc::Service>()
        .map_err(ipc_err("create waitset"))?;
    let mut daemon = Daemon {
        settings,
        names,
        ports,
        node,
        model: processor,
        clients: Vec::new(),
        next_first: 0,
        unusable: FxHashMap::default(),
        turned_away: Vec::new(),
        retired: Counters {
            dead_nodes_cleaned: cleaned.cleanups,
            ..Counters::default()
        },
        started: Instant::now(),
        last_log: Instant::now(),
        logged: Counters::default(),
    };
    let g_mesh = waitset
        .attach_notification(&listeners.mesh)
        .map_err(ipc_err("attach mesh listener"))?;
    let g_state = waitset
        .attach_notification(&listeners.state)
        .map_err(ipc_err("attach state listener"))?;
    let g_control = waitset
        .attach_notification(&listeners.control)
        .map_err(ipc_err("attach control listener"))?;
    let g_tick = waitset
        .attach_interval(Duration::from_millis(
            daemon.settings.housekeeping_interval_ms.max(1),
        ))
        .map_err(ipc_err("attach interval"))?;
    info!(
        session,
        max_clients = daemon.settings.max_clients,
        "serving untangle/{session}/{{mesh,state,control}}"
    );

    loop {
        let mut woken = Woken::default();
        let result = waitset
            .wait_and_process_once(|id| {
                woken.mesh |= id.has_event_from(&g_mesh);
                woken.state |= id.has_event_from(&g_state);
                woken.control |= id.has_event_from(&g_control);
                woken.tick |= id.has_event_from(&g_tick) || id.has_missed_deadline(&g_tick);
                CallbackProgression::Continue
            })
            .map_err(ipc_err("wait"))?;
        match result {
            WaitSetRunResult::TerminationRequest | WaitSetRunResult::Interrupt => {
                info!("termination requested by signal");
                break;
            }
            WaitSetRunResult::StopRequest | WaitSetRunResult::AllEventsHandled => {}
        }
        if shutdown.is_triggered() {
            info!("shutdown requested");
            break;
        }
        let mut stats_requested = false;
        // Consume the notifications; the subscribers are drained regardless, so a coalesced or
        // early event never loses a sample.
        if woken.mesh {
            let _ = listeners.mesh.try_wait(|_| {});
        }
        if woken.state {
            let _ = listeners.state.try_wait(|_| {});
        }
        if woken.control {
            let _ = listeners.control.try_wait(|a| {
                stats_requested |= a.id.as_value() == event::STATS_REQUEST;
            });
        }
        daemon.serve_meshes();
        daemon.serve_newest_states();
        if stats_requested {
            daemon.publish_stats();
        }
        if woken.tick {
            daemon.housekeeping();
        }
    }
    drop((g_mesh, g_state, g_control, g_tick));
    daemon.publish_stats();
    let c = daemon.totals();
    info!(
        frames_in = c.frames_in,
        answered = c.answered,
        skipped = c.skipped,
        bad = c.bad,
        meshes_in = c.meshes_in,
        meshes_bad = c.meshes_bad,
        "stopped"
    );
    Ok(c)
}

/// Loans a corrections sample on a client's channel, writes `header` and (when given) one
/// correction per vertex of `out`, stamps the header's "daemon total" (`timing::DAEMON_TOTAL`,
/// from `t0` to the sample ready to send), sends it and wakes the client. Failures are logged:
/// the daemon keeps serving.
fn publish_corrections(
    ports: &ClientPorts,
    writer: &mut CorrectionsWriter,
    header: &CorrectionsHeader,
    out: Option<&FrameOutput>,
    t0: Instant,
) {
    let n = out.map_or(0, |o| o.vertex_count);
    let sample = match ports.corr_pub.loan_slice_uninit(n) {
        Ok(s) => s,
        Err(e) => {
            warn!("loaning a corrections sample of {n} vertices failed: {e:?}");
            return;
        }
    };
    let mut sample = sample;
    *sample.user_header_mut() = *header;
    sample.user_header_mut().vertex_count = n as u32;
    let mut sample = writer.write(sample, out);
    sample.user_header_mut().timings_ms[timing::DAEMON_TOTAL] = t0.elapsed().as_secs_f32() * 1e3;
    if let Err(e) = sample.send() {
        warn!("sending corrections failed: {e:?}");
        return;
    }
    if let Err(e) = ports
        .corr_notify
        .notify_with_custom_event_id(EventId::new(event::CORRECTIONS_SENT))
    {
        warn!("waking the client failed: {e:?}");
    }
}

/// Runs one frame of a client: header checks against its mesh, then its processor. Runs on a
/// worker thread; the output is copied into `work.out`.
fn run_frame(work: &mut Work, h: &StateHeader, payload: &[f32]) -> Result<(), FrameError> {
    let Work {
        processor,
        held,
        last_processed,
        out,
    } = work;
    let held = held.as_mut();
    let result = check_state(h, payload.len(), held.as_ref().map(|s| s.key())).and_then(|()| {
        let state = held.ok_or(FrameError::UnknownGeneration {
            got: h.generation,
            have: None,
        })?;
        processor.set_frame_dt(h.dt as f64);
        processor.set_frame_number(h.frame);
        // Unnumbered frames (sequence 0) are taken as consecutive.
        let consecutive = h.sequence == 0
            || last_processed.is_some_and(|l| l.wrapping_add(1).max(1) == h.sequence);
        if !consecutive {
            processor.motion_unknown();
        }
        let o = processor.process(payload, &mut state.mesh, &state.topo)?;
        out.copy_from(o);
        Ok(())
    });
    *last_processed = match &result {
        Ok(()) if h.sequence != 0 => Some(h.sequence),
        _ => None,
    };
    result
}

impl Daemon<'_> {
    fn totals(&self) -> Counters {
        let mut c = self.retired;
        for client in &self.clients {
            c.add(&client.counters);
        }
        c
    }

    /// Finds the client of id `id`, or takes it on: opens its answer channel (once a
    /// [`RETRY_AFTER`] if that fails) if there is room, else keeps a channel to turn it away.
    fn route(&mut self, id: u32) -> Route {
        if let Some(i) = self.clients.iter().position(|c| c.id == id) {
            return Route::Client(i);
        }
        if let Some(i) = self.turned_away.iter().position(|t| t.0 == id) {
            if self.clients.len() >= self.settings.max_clients {
                self.turned_away[i].3 = Instant::now();
                return Route::TurnedAway(i);
            }
            // A place was freed: the client turned away is served now.
            let (_, ports, writer, _) = self.turned_away.swap_remove(i);
            return Route::Client(self.join(id, ports, writer));
        }
        if self
            .unusable
            .get(&id)
            .is_some_and(|t| t.elapsed() < RETRY_AFTER)
        {
            return Route::Nowhere;
        }
        if id == 0 {
            self.unusable.insert(id, Instant::now());
            warn!("a client sent client_id 0: it has no answer channel, its samples are dropped");
            return Route::Nowhere;
        }
        let names = self.names.client(id);
        let ports = match ClientPorts::open(&self.node, &names, self.settings.expected_vertices) {
            Ok(p) => p,
            Err(why) => {
                self.unusable.insert(id, Instant::now());
                warn!(
                    client = format!("{id:08x}"),
                    "cannot answer this client: {why}"
                );
                return Route::Nowhere;
            }
        };
        self.unusable.remove(&id);
        // The client may have subscribed to the announcement after the last one was sent: send
        // it again, so it is there before the client's first answer.
        if let Err(e) = self.ports.announce() {
            warn!("could not announce the daemon: {e}");
        }
        if self.clients.len() >= self.settings.max_clients {
            warn!(
                client = format!("{id:08x}"),
                max_clients = self.settings.max_clients,
                "too many clients: this one is answered too_many_clients"
            );
            self.turned_away
                .push((id, ports, CorrectionsWriter::default(), Instant::now()));
            return Route::TurnedAway(self.turned_away.len() - 1);
        }
        Route::Client(self.join(id, ports, CorrectionsWriter::default()))
    }

    /// Takes client `id` on, with its channel open: its own processor, no mesh yet.
    fn join(&mut self, id: u32, ports: ClientPorts, writer: CorrectionsWriter) -> usize {
        info!(
            client = format!("{id:08x}"),
            clients = self.clients.len() + 1,
            "client joined"
        );
        self.clients.push(Client {
            id,
            ports,
            writer,
            work: Some(Box::new(Work {
                processor: self.model.new_client(id),
                held: None,
                last_processed: None,
                out: FrameOutput::default(),
            })),
            counters: Counters::default(),
            last_frame: 0,
            last_seen: 0,
            last_seen_at: Instant::now(),
        });
        self.clients.len() - 1
    }

    /// Answers `too_many_clients` to a turned-away client.
    fn turn_away(&mut self, i: usize, mut header: CorrectionsHeader, t0: Instant) {
        header.status = Status::TooManyClients.code();
        header.set_reason(&format!(
            "the daemon serves its most clients ({}); close one or start a daemon on another session",
            self.settings.max_clients
        ));
        let (_, ports, writer, _) = &mut self.turned_away[i];
        publish_corrections(ports, writer, &header, None, t0);
    }

    fn serve_meshes(&mut self) {
        loop {
            let sample = match self.ports.mesh_sub.receive() {
                Ok(Some(s)) => s,
                Ok(None) => return,
                Err(e) => {
                    warn!("receiving a mesh failed: {e:?}");
                    return;
                }
            };
            let t0 = Instant::now();
            let h = *sample.user_header();
            let mut header = CorrectionsHeader {
                generation: h.generation,
                frame: MESH_ACK_FRAME,
                answer: answer::MESH,
                ..CorrectionsHeader::default()
            };
            let c = match self.route(h.client_id) {
                Route::Client(c) => c,
                Route::TurnedAway(i) => {
                    drop(sample);
                    self.turn_away(i, header, t0);
                    continue;
                }
                Route::Nowhere => {
                    self.retired.meshes_in += 1;
                    self.retired.meshes_bad += 1;
                    continue;
                }
            };
            let _span = info_span!(
                "mesh",
                client = format!("{:08x}", h.client_id),
                generation = h.generation
            )
            .entered();
            let limits = &self.settings.limits;
            let client = &mut self.clients[c];
            client.counters.meshes_in += 1;
            let Some(work) = client.work.as_mut() else {
                continue;
            };
            let result =
                MeshState::from_sample(&h, sample.payload(), limits, work.processor.as_mut());
            drop(sample);
            let (status, reason) = match result {
                Ok(state) => {
                    info!(
                        vertices = state.mesh.vertex_count(),
                        triangles = state.mesh.triangle_count(),
                        components = state.topo.component_count,
                        physical = state.physics.is_physical(),
                        dt = state.physics.dt,
                        thickness = state.physics.thickness,
                        self_contact = ?state.physics.self_contact,
                        "mesh accepted"
                    );
                    if !state.physics.is_physical() {
                        info!("no masses or no time step declared: corrections in response units (stiffness x distance); declare them for physical units");
                    }
                    work.held = Some(state);
                    work.last_processed = None;
                    // Frames before the first one received were lost since now.
                    client.last_seen = 0;
                    client.last_seen_at = Instant::now();
                    (Status::Ok, String::new())
                }
                Err(e) => {
                    client.counters.meshes_bad += 1;
                    warn!("mesh rejected: {e}");
                    // A rejected mesh replaces nothing, but frames of its generation are unknown.
                    (e.status(), e.to_string())
                }
            };
            header.status = status.code();
            header.frames_skipped = client.counters.skipped;
            header.set_reason(&reason);
            publish_corrections(&client.ports, &mut client.writer, &header, None, t0);
        }
    }

    /// Takes every frame waiting, keeps each client's newest, and answers those.
    fn serve_newest_states(&mut self) {
        // The daemon's time for a frame starts before it is received.
        let t0 = Instant::now();
        let mut pending: Vec<Pending> = Vec::new();
        // Client index -> its entry in `pending`.
        let mut slot_of: FxHashMap<usize, usize> = FxHashMap::default();
        loop {
            let s = match self.ports.state_sub.receive() {
                Ok(Some(s)) => s,
                Ok(None) => break,
                Err(e) => {
                    warn!("receiving a frame failed: {e:?}");
                    break;
                }
            };
            let h = *s.user_header();
            let c = match self.route(h.client_id) {
                Route::Client(c) => c,
                Route::TurnedAway(i) => {
                    drop(s);
                    let header = CorrectionsHeader {
                        generation: h.generation,
                        frame: h.frame,
                        answer: answer::FRAME,
                        client_time_ns: h.client_time_ns,
                        ..CorrectionsHeader::default()
                    };
                    self.turn_away(i, header, t0);
                    continue;
                }
                Route::Nowhere => {
                    self.retired.frames_in += 1;
                    self.retired.bad += 1;
                    continue;
                }
            };
            let client = &mut self.clients[c];
            client.counters.frames_in += 1;
            count_gap(client, &h);
            let entry = Pending {
                client: c,
                sample: s,
                header: h,
            };
            match slot_of.get(&c) {
                Some(&k) => {
                    // A newer frame of this client: the older one is skipped.
                    client.counters.skipped += 1;
                    pending[k] = entry;
                }
                None => {
                    slot_of.insert(c, pending.len());
                    pending.push(entry);
                }
            }
        }
        if pending.is_empty() {
            return;
        }
        // Round robin: this round starts after where the last one started.
        let n = self.clients.len().max(1);
        let first = self.next_first % n;
        pending.sort_by_key(|p| (p.client + n - first) % n);
        self.next_first = (first + 1) % n;
        self.run_round(&pending, t0);
        drop(pending);
        self.maybe_log();
    }

    /// Runs one frame per client of `pending` (one inline, several on the rayon pool) and
    /// publishes each answer as soon as it is ready.
    fn run_round(&mut self, pending: &[Pending], t0: Instant) {
        if let [p] = pending {
            let Some(mut work) = self.clients[p.client].work.take() else {
                return;
            };
            let result = run_frame(&mut work, &p.header, p.sample.payload());
            self.answer(p, work, result, t0);
            return;
        }
        let (tx, rx) = std::sync::mpsc::channel::<(usize, Box<Work>, Result<(), FrameError>)>();
        let mut started = 0;
        rayon::in_place_scope(|scope| {
            for (k, p) in pending.iter().enumerate() {
                let Some(mut work) = self.clients[p.client].work.take() else {
                    continue;
                };
                let header = p.header;
                let payload: &[f32] = p.sample.payload();
                let tx = tx.clone();
                started += 1;
                scope.spawn(move |_| {
                    let result = run_frame(&mut work, &header, payload);
                    let _ = tx.send((k, work, result));
                });
            }
            for _ in 0..started {
                let Ok((k, work, result)) = rx.recv() else {
                    break;
                };
                self.answer(&pending[k], work, result, t0);
            }
        });
    }

    /// Publishes the answer to a client's frame and gives the client its work back.
    fn answer(
        &mut self,
        p: &Pending,
        work: Box<Work>,
        result: Result<(), FrameError>,
        t0: Instant,
    ) {
        let h = p.header;
        let client = &mut self.clients[p.client];
        let _span = info_span!(
            "frame",
            client = format!("{:08x}", client.id),
            generation = h.generation,
            frame = h.frame
        )
        .entered();
        let mut header = CorrectionsHeader {
            generation: h.generation,
            frame: h.frame,
            client_time_ns: h.client_time_ns,
            ..CorrectionsHeader::default()
        };
        match result {
            Ok(()) => {
                header.status = Status::Ok.code();
                work.out.write_header(&mut header);
                client.counters.answered += 1;
                client.last_frame = h.frame;
                header.frames_skipped = client.counters.skipped;
                let pairs = work.out.intersecting_pairs;
                publish_corrections(
                    &client.ports,
                    &mut client.writer,
                    &header,
                    Some(&work.out),
                    t0,
                );
                // Receive to notified: everything the daemon did for this frame, the
                // processor's time included (the processor's own times are in the header).
                let daemon_ns = t0.elapsed().as_nanos() as u64;
                debug!(pairs, daemon_ns, "answered");
            }
            Err(e) => {
                client.counters.bad += 1;
                header.status = e.status().code();
                header.set_reason(&e.to_string());
                header.frames_skipped = client.counters.skipped;
                warn!("bad frame: {e}");
                publish_corrections(&client.ports, &mut client.writer, &header, None, t0);
            }
        }
        client.work = Some(work);
    }

    /// Publishes each client's counters on its own channel.
    fn publish_stats(&mut self) {
        let uptime = self.started.elapsed().as_millis() as u64;
        let cleaned = self.retired.dead_nodes_cleaned;
        for client in &self.clients {
            let mut c = client.counters;
            c.dead_nodes_cleaned = cleaned;
            let stats = c.to_stats(client.generation().unwrap_or(0), client.last_frame, uptime);
            match client.ports.stats_pub.send_copy(stats) {
                Ok(_) => {
                    let _ = client
                        .ports
                        .stats_notify
                        .notify_with_custom_event_id(EventId::new(event::STATS_SENT));
                }
                Err(e) => warn!("publishing the counters failed: {e:?}"),
            }
        }
    }

    /// Cleans up dead nodes, then drops the clients that no longer read their answers (their
    /// mesh, processor and channel with them).
    fn housekeeping(&mut self) {
        let c = self.node.try_cleanup_dead_nodes();
        if c.cleanups > 0 || c.failed_cleanups > 0 {
            info!(
                cleaned = c.cleanups,
                failed = c.failed_cleanups,
                "dead nodes cleaned up"
            );
        }
        self.retired.dead_nodes_cleaned += c.cleanups;
        let mut i = 0;
        while i < self.clients.len() {
            if self.clients[i].ports.client_attached() {
                i += 1;
                continue;
            }
            let gone = self.clients.remove(i);
            self.retired.add(&gone.counters);
            info!(
                client = format!("{:08x}", gone.id),
                clients = self.clients.len(),
                answered = gone.counters.answered,
                "client left: its state is freed"
            );
        }
        self.turned_away
            .retain(|t| t.1.client_attached() && t.3.elapsed() < RETRY_AFTER * 5);
        self.unusable.retain(|_, t| t.elapsed() < RETRY_AFTER);
        self.maybe_log();
    }

    fn maybe_log(&mut self) {
        if self.last_log.elapsed() < Duration::from_millis(self.settings.log_interval_ms) {
            return;
        }
        self.last_log = Instant::now();
        let c = self.totals();
        if c != self.logged {
            info!(
                clients = self.clients.len(),
                frames_in = c.frames_in,
                answered = c.answered,
                skipped = c.skipped,
                bad = c.bad,
                meshes_in = c.meshes_in,
                meshes_bad = c.meshes_bad,
                dead_nodes_cleaned = c.dead_nodes_cleaned,
                "counters"
            );
            self.logged = c;
        }
    }
}

/// Samples whose sequence numbers lie between the last one received and this one never reached
/// the daemon (overwritten in the client's buffer while the daemon was busy): they count as
/// skipped. No client publishes more than one frame a microsecond, so a jump larger than the
/// microseconds since the last sample (or a step back) is the client renumbering, not frames
/// lost: the count starts again from it, and a client cannot inflate its counter.
fn count_gap(client: &mut Client, h: &StateHeader) {
    let held = client.generation();
    let numbered =
        h.magic == untangle_proto::MAGIC && h.sequence != 0 && held == Some(h.generation);
    if !numbered {
        return;
    }
    let now = Instant::now();
    let last = client.last_seen;
    let gap = u64::from(h.sequence.wrapping_sub(last)).saturating_sub(1);
    let plausible = (now - client.last_seen_at).as_micros();
    if h.sequence > last && u128::from(gap) <= plausible {
        client.counters.skipped += gap;
    }
    client.last_seen = h.sequence;
    client.last_seen_at = now;
}
