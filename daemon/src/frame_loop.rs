//! The daemon's loop: wait in a WaitSet on the mesh, state and control events and a housekeeping
//! interval; answer meshes and the newest frame; publish counters on request; clean up dead nodes.

use crate::counters::Counters;
use crate::ports::{ipc_err, DaemonPorts};
use crate::process::{FrameOutput, FrameProcessor};
use crate::session::MeshState;
use crate::settings::ServeSettings;
use crate::shutdown::Shutdown;
use crate::validate_frame::{check_state, FrameError};
use crate::write_corrections::CorrectionsWriter;
use crate::ServeError;
use iceoryx2::prelude::*;
use iceoryx2::waitset::WaitSetRunResult;
use std::time::{Duration, Instant};
use tracing::{debug, info, info_span, warn};
use untangle_proto::{
    answer, event, timing, CorrectionsHeader, ServiceNames, StateHeader, Status, MESH_ACK_FRAME,
};

/// A running daemon's state (everything but the WaitSet and its listeners).
struct Daemon<'p> {
    settings: ServeSettings,
    ports: DaemonPorts,
    node: Node<ipc::Service>,
    processor: &'p mut dyn FrameProcessor,
    writer: CorrectionsWriter,
    held: Option<MeshState>,
    counters: Counters,
    last_frame: u64,
    /// The last sequence number received for the held generation, to count samples that were
    /// overwritten in the subscriber buffer (never received) as skipped; 0 until the first
    /// (a generation's frames are numbered from 1).
    last_seen: u32,
    /// When the sample numbered `last_seen` was received (or the mesh accepted).
    last_seen_at: Instant,
    /// The sequence number of the last frame processed without error (the closed loop measures
    /// motion between consecutive frames only).
    last_processed: Option<u32>,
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
/// final counters.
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
    let (listeners, ports) = DaemonPorts::create(&node, &names, settings.expected_vertices)?;
    let waitset = WaitSetBuilder::new()
        .signal_handling_mode(SignalHandlingMode::HandleTerminationRequests)
        .create::<ipc::Service>()
        .map_err(ipc_err("create waitset"))?;
    let mut daemon = Daemon {
        settings: settings.clone(),
        ports,
        node,
        processor,
        writer: CorrectionsWriter::default(),
        held: None,
        counters: Counters {
            dead_nodes_cleaned: cleaned.cleanups,
            ..Counters::default()
        },
        last_frame: 0,
        last_seen: 0,
        last_seen_at: Instant::now(),
        last_processed: None,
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
            settings.housekeeping_interval_ms.max(1),
        ))
        .map_err(ipc_err("attach interval"))?;
    info!(
        session,
        "serving untangle/{session}/{{mesh,state,corrections,stats,control}}"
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
        daemon.serve_newest_state();
        if stats_requested {
            daemon.publish_stats();
        }
        if woken.tick {
            daemon.housekeeping();
        }
    }
    drop((g_mesh, g_state, g_control, g_tick));
    daemon.publish_stats();
    let c = daemon.counters;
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

/// Loans a corrections sample, writes `header` and (when given) one correction per vertex of
/// `out`, stamps the header's "daemon total" (`timing::DAEMON_TOTAL`, from `t0` to the sample
/// ready to send), sends it and wakes the clients. Failures are logged: the daemon keeps serving.
fn publish_corrections(
    ports: &DaemonPorts,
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
        warn!("waking the clients failed: {e:?}");
    }
}

impl Daemon<'_> {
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
            self.counters.meshes_in += 1;
            let h = *sample.user_header();
            let _span = info_span!("mesh", generation = h.generation).entered();
            let result =
                MeshState::from_sample(&h, sample.payload(), &self.settings.limits, self.processor);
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
                    self.held = Some(state);
                    // Frames before the first one received were lost since now.
                    self.last_seen = 0;
                    self.last_seen_at = Instant::now();
                    self.last_processed = None;
                    (Status::Ok, String::new())
                }
                Err(e) => {
                    self.counters.meshes_bad += 1;
                    warn!("mesh rejected: {e}");
                    // A rejected mesh replaces nothing, but frames of its generation are unknown.
                    (e.status(), e.to_string())
                }
            };
            let mut header = CorrectionsHeader {
                generation: h.generation,
                frame: MESH_ACK_FRAME,
                answer: answer::MESH,
                status: status.code(),
                frames_skipped: self.counters.skipped,
                ..CorrectionsHeader::default()
            };
            header.set_reason(&reason);
            publish_corrections(&self.ports, &mut self.writer, &header, None, t0);
        }
    }

    fn serve_newest_state(&mut self) {
        // The daemon's time for a frame starts before it is received.
        let t0 = Instant::now();
        let mut newest = None;
        loop {
            match self.ports.state_sub.receive() {
                Ok(Some(s)) => {
                    self.counters.frames_in += 1;
                    if newest.is_some() {
                        self.counters.skipped += 1;
                    }
                    self.count_gap(s.user_header());
                    newest = Some(s);
                }
                Ok(None) => break,
                Err(e) => {
                    warn!("receiving a frame failed: {e:?}");
                    break;
                }
            }
        }
        let Some(sample) = newest else { return };
        let h: StateHeader = *sample.user_header();
        let _span = info_span!("frame", generation = h.generation, frame = h.frame).entered();
        let mut header = CorrectionsHeader {
            generation: h.generation,
            frame: h.frame,
            client_time_ns: h.client_time_ns,
            ..CorrectionsHeader::default()
        };
        let held = self.held.as_mut();
        let result = check_state(&h, sample.payload().len(), held.as_ref().map(|s| s.key()))
            .and_then(|()| {
                let state = held.ok_or(FrameError::UnknownGeneration {
                    got: h.generation,
                    have: None,
                })?;
                self.processor.set_frame_dt(h.dt as f64);
                // Unnumbered frames (sequence 0) are taken as consecutive.
                let consecutive = h.sequence == 0
                    || self
                        .last_processed
                        .is_some_and(|l| l.wrapping_add(1).max(1) == h.sequence);
                if !consecutive {
                    self.processor.motion_unknown();
                }
                self.processor
                    .process(sample.payload(), &mut state.mesh, &state.topo)
            });
        self.last_processed = match &result {
            Ok(_) if h.sequence != 0 => Some(h.sequence),
            _ => None,
        };
        match result {
            Ok(out) => {
                drop(sample);
                header.status = Status::Ok.code();
                out.write_header(&mut header);
                self.counters.answered += 1;
                self.last_frame = h.frame;
                header.frames_skipped = self.counters.skipped;
                let pairs = out.intersecting_pairs;
                publish_corrections(&self.ports, &mut self.writer, &header, Some(out), t0);
                // Receive to notified: everything the daemon did for this frame, the processor's
                // time included (the overhead benchmark reads it from this event; the processor's
                // own times are in the header).
                let daemon_ns = t0.elapsed().as_nanos() as u64;
                debug!(pairs, daemon_ns, "answered");
            }
            Err(e) => {
                drop(sample);
                self.counters.bad += 1;
                header.status = e.status().code();
                header.set_reason(&e.to_string());
                header.frames_skipped = self.counters.skipped;
                warn!("bad frame: {e}");
                publish_corrections(&self.ports, &mut self.writer, &header, None, t0);
            }
        }
        self.maybe_log();
    }

    /// Samples whose sequence numbers lie between the last one received and this one never
    /// reached the daemon (overwritten in its buffer while it was busy): they count as skipped.
    /// No client publishes more than one frame a microsecond, so a jump larger than the
    /// microseconds since the last sample (or a step back) is the client renumbering, not frames
    /// lost: the count starts again from it, and one client cannot inflate the counter.
    fn count_gap(&mut self, h: &StateHeader) {
        let held = self.held.as_ref().map(|s| s.generation);
        let numbered =
            h.magic == untangle_proto::MAGIC && h.sequence != 0 && held == Some(h.generation);
        if !numbered {
            return;
        }
        let now = Instant::now();
        let last = self.last_seen;
        let gap = u64::from(h.sequence.wrapping_sub(last)).saturating_sub(1);
        let plausible = (now - self.last_seen_at).as_micros();
        if h.sequence > last && u128::from(gap) <= plausible {
            self.counters.skipped += gap;
        }
        self.last_seen = h.sequence;
        self.last_seen_at = now;
    }

    fn publish_stats(&mut self) {
        let generation = self.held.as_ref().map_or(0, |s| s.generation);
        let stats = self.counters.to_stats(
            generation,
            self.last_frame,
            self.started.elapsed().as_millis() as u64,
        );
        match self.ports.stats_pub.send_copy(stats) {
            Ok(_) => {
                let _ = self
                    .ports
                    .stats_notify
                    .notify_with_custom_event_id(EventId::new(event::STATS_SENT));
            }
            Err(e) => warn!("publishing the counters failed: {e:?}"),
        }
    }

    fn housekeeping(&mut self) {
        let c = self.node.try_cleanup_dead_nodes();
        if c.cleanups > 0 || c.failed_cleanups > 0 {
            info!(
                cleaned = c.cleanups,
                failed = c.failed_cleanups,
                "dead nodes cleaned up"
            );
        }
        self.counters.dead_nodes_cleaned += c.cleanups;
        self.maybe_log();
    }

    fn maybe_log(&mut self) {
        if self.last_log.elapsed() < Duration::from_millis(self.settings.log_interval_ms) {
            return;
        }
        self.last_log = Instant::now();
        let c = self.counters;
        if c != self.logged {
            info!(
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
