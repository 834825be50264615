//! Rust client of the `untangle` sidecar daemon.
//!
//! A simulator connects to a session served by `untangle serve --session NAME`, sends its mesh
//! (triangles, uvs and its [`Physics`]: vertex masses, time step, collision thickness, and whether
//! it has self-collision of its own) once, then every step publishes its positions and waits for
//! that frame's corrections: per vertex one correction as a force, a velocity change and a
//! position change, and CCD flags.
//!
//! # A simulator loop
//! ```no_run
//! use untangle_client::{Client, ClientOptions};
//! # fn simulate(_: &mut [[f32; 3]], _: &[untangle_proto::VertexCorrection]) {}
//! # let (triangles, uvs, mut positions): (Vec<[u32; 3]>, Vec<[f32; 2]>, Vec<[f32; 3]>) = (vec![], vec![], vec![]);
//! let mut client = Client::connect("demo", ClientOptions::default())?;
//! // 1 g a vertex, a 2 ms step: the corrections come in physical units.
//! let physics = untangle_client::Physics {
//!     mass: untangle_client::Mass::Uniform(0.001),
//!     dt: 0.002,
//!     ..Default::default()
//! };
//! client.set_mesh_with(&triangles, &uvs, &physics)?;  // waits for the daemon's acknowledgement
//! for frame in 0..600u64 {
//!     let answer = client.step(frame, &positions)?;   // publish zero-copy, wait (with timeout)
//!     if answer.is_ok() {
//!         // force, velocity change, position change (one correction) and CCD flags per vertex
//!         simulate(&mut positions, answer.corrections());
//!     }
//! }
//! # Ok::<(), untangle_client::ClientError>(())
//! ```
//! [`Client::step_with`] lets the simulator write its positions straight into the loaned shared
//! memory instead of copying them from a slice.
//!
//! # Many clients, one daemon
//! Any number of clients (up to the daemon's `max_clients`) connect to one session: each creates
//! its own answer channel under a random client id, which its mesh and frames carry, and gets
//! its own mesh, state and answers.
//!
//! # Whose answers
//! The client takes answers only from the session's daemon: at connect the session's services
//! must have exactly the protocol's limits, its answer channel admits one publisher, and an
//! answer counts only when its publisher is on the node that announced itself on
//! `untangle/S/daemon` (a service whose one publisher is the daemon's, see
//! [`untangle_proto::DaemonInfo`]). Anything else is dropped unread.

use iceoryx2::identifiers::UniqueNodeId;
use iceoryx2::identifiers::UniquePublisherId;
use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use iceoryx2::sample::Sample;
use iceoryx2::service::builder::event::{EventCreateError, EventOpenError};
use iceoryx2::service::builder::publish_subscribe::{
    PublishSubscribeCreateError, PublishSubscribeOpenError,
};
use iceoryx2::service::port_factory::publish_subscribe::PortFactory as PubSubFactory;
use iceoryx2::service::port_factory::PortFactory;
use std::time::{Duration, Instant};
use untangle_proto::services::SessionConfigs;
use untangle_proto::{
    answer, event, mass_mode, self_contact, services, uv_mode, ClientNames, CorrectionsHeader,
    DaemonInfo, MeshHeader, ServiceNames, StateHeader, Stats, Status, VertexCorrection,
};

pub use untangle_proto as proto;
pub use untangle_proto::units;

/// What went wrong on the client side. Each variant says what to do about it.
#[derive(Debug, thiserror::Error)]
pub enum ClientError {
    /// The session name is not usable.
    #[error(transparent)]
    BadSession(#[from] untangle_proto::BadSessionName),
    /// No daemon has created the session's services.
    #[error("no daemon serves session `{session}` (start `untangle serve --session {session}`): {detail}")]
    NoDaemon { session: String, detail: String },
    /// The session holds as many clients as the protocol allows.
    #[error("session `{session}` is full ({detail}): close a client, or use another session")]
    SessionFull { session: String, detail: String },
    /// The session's services were set up by another program than an untangle daemon.
    #[error("session `{session}` is not an untangle daemon's: service {service} {detail} (stop the program that holds it, or pick another session)")]
    ForeignSession {
        session: String,
        service: String,
        detail: String,
    },
    /// No answer arrived in time.
    #[error("no answer from the daemon of session `{session}` within {timeout:?} for {what} (is the daemon running? restart it and send the mesh again)")]
    Timeout {
        session: String,
        timeout: Duration,
        what: String,
    },
    /// The daemon rejected the mesh.
    #[error("the daemon rejected the mesh: {status}: {reason}")]
    MeshRejected { status: String, reason: String },
    /// A frame was published before any mesh.
    #[error("no mesh sent yet: call set_mesh before step")]
    NoMesh,
    /// The arguments do not fit the mesh.
    #[error("{0}")]
    BadInput(String),
    /// An iceoryx2 operation failed.
    #[error("iceoryx2: {0}")]
    Ipc(String),
}

fn ipc<E: std::fmt::Debug>(what: &'static str) -> impl FnOnce(E) -> ClientError {
    move |e| ClientError::Ipc(format!("{what}: {e:?}"))
}

/// The vertex masses a mesh declares ([`Physics::mass`]).
#[derive(Clone, Debug, Default, PartialEq)]
pub enum Mass {
    /// Not given: the daemon answers in response units (`untangle_proto::units::RESPONSE`).
    #[default]
    Unknown,
    /// One mass for every vertex (the simulator's mass unit, > 0).
    Uniform(f32),
    /// One mass per vertex; `0` pins a vertex (no correction moves it).
    PerVertex(Vec<f32>),
}

/// What the daemon needs to know of the simulator to send corrections in physical units.
/// `Physics::default()` declares nothing (response units).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Physics {
    pub mass: Mass,
    /// Time step in seconds (0: not given; [`Client::set_dt`] can give it per frame).
    pub dt: f32,
    /// Collision thickness in world units (0: not given).
    pub thickness: f32,
    /// Whether the simulator keeps the cloth from passing through itself, or the daemon does.
    pub self_contact: SelfContact,
}

/// Who keeps the cloth from passing through itself ([`Physics::self_contact`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum SelfContact {
    /// The simulator has cloth-cloth (self-)collision of its own; the daemon only untangles.
    #[default]
    Simulator,
    /// The simulator has none: besides untangling, the daemon pushes apart vertices about to come
    /// closer than the thickness to a triangle of the cloth ([`Answer::kept_apart`] counts them).
    Daemon,
}

impl SelfContact {
    /// The wire value ([`untangle_proto::self_contact`]).
    pub fn code(self) -> u32 {
        match self {
            SelfContact::Simulator => self_contact::SIMULATOR,
            SelfContact::Daemon => self_contact::DAEMON,
        }
    }

    /// The declaration of wire value `code`, if known.
    pub fn from_code(code: u32) -> Option<SelfContact> {
        match code {
            self_contact::SIMULATOR => Some(SelfContact::Simulator),
            self_contact::DAEMON => Some(SelfContact::Daemon),
            _ => None,
        }
    }
}

/// Connection options.
#[derive(Clone, Debug)]
pub struct ClientOptions {
    /// How long [`Client::step`], [`Client::wait`] and [`Client::set_mesh`] wait for an answer.
    pub timeout: Duration,
    /// Vertices expected, to size the first shared-memory segment (it grows as needed).
    pub expected_vertices: usize,
}

impl Default for ClientOptions {
    fn default() -> Self {
        ClientOptions {
            timeout: Duration::from_secs(2),
            expected_vertices: 1024,
        }
    }
}

type CorrectionsSample = Sample<ipc::Service, [VertexCorrection], CorrectionsHeader>;

/// The daemon's answer to one frame (or to a mesh): a borrowed shared-memory sample, read in
/// place. Hold at most one `Answer` while asking for the next (the subscriber may borrow two
/// samples at a time); drop it when done.
pub struct Answer {
    sample: CorrectionsSample,
    received: Instant,
}

impl Answer {
    /// The header: status, counts, timings.
    pub fn header(&self) -> &CorrectionsHeader {
        self.sample.user_header()
    }
    /// The status (`None` for a code this client does not know).
    pub fn status(&self) -> Option<Status> {
        self.header().status()
    }
    /// Whether the status is ok.
    pub fn is_ok(&self) -> bool {
        self.header().status == Status::Ok.code()
    }
    /// Why the status is not ok.
    pub fn reason(&self) -> String {
        self.header().reason()
    }
    /// One correction per vertex (empty unless ok). The length is taken from the header.
    pub fn corrections(&self) -> &[VertexCorrection] {
        let p = self.sample.payload();
        &p[..(self.header().vertex_count as usize).min(p.len())]
    }
    /// Intersecting triangle pairs in the frame.
    pub fn intersecting_pairs(&self) -> u32 {
        self.header().intersecting_pairs
    }
    /// Vertices the daemon pushed apart this frame to keep the cloth from passing through itself
    /// (0 unless the mesh declared [`SelfContact::Daemon`]).
    pub fn kept_apart(&self) -> u32 {
        self.header().kept_apart
    }
    /// When this client received the answer.
    pub fn received_at(&self) -> Instant {
        self.received
    }
}

/// The stats service and the two event services of a client's answer channel.
struct ChannelServices {
    _stats: PubSubFactory<ipc::Service, Stats, ()>,
    _corr_event: iceoryx2::service::port_factory::event::PortFactory<ipc::Service>,
    _stats_event: iceoryx2::service::port_factory::event::PortFactory<ipc::Service>,
}

/// A client's own answer channel: the services it creates under a fresh client id, and its
/// ports on them.
struct AnswerChannel {
    id: u32,
    corr_svc: PubSubFactory<ipc::Service, [VertexCorrection], CorrectionsHeader>,
    corr_sub: Subscriber<ipc::Service, [VertexCorrection], CorrectionsHeader>,
    corr_listen: Listener<ipc::Service>,
    stats_sub: Subscriber<ipc::Service, Stats, ()>,
    stats_listen: Listener<ipc::Service>,
    services: ChannelServices,
}

impl AnswerChannel {
    /// Creates the channel under a random nonzero id; an id whose services exist (another
    /// client's) is passed over for another.
    fn create(
        node: &Node<ipc::Service>,
        names: &ServiceNames,
    ) -> Result<AnswerChannel, ClientError> {
        use std::hash::{BuildHasher, Hasher};
        let mut last = String::new();
        for attempt in 0..16u64 {
            let mut h = std::collections::hash_map::RandomState::new().build_hasher();
            h.write_u64(attempt);
            h.write_u32(std::process::id());
            let id = (h.finish() as u32).max(1);
            match Self::create_as(node, &names.client(id), id) {
                Ok(Some(c)) => return Ok(c),
                Ok(None) => last = format!("client id {id:08x} is taken"),
                Err(e) => return Err(e),
            }
        }
        Err(ClientError::Ipc(format!(
            "no free client id for an answer channel ({last})"
        )))
    }

    /// `None` when a service of this id exists already.
    fn create_as(
        node: &Node<ipc::Service>,
        names: &ClientNames,
        id: u32,
    ) -> Result<Option<AnswerChannel>, ClientError> {
        let sname = |s: &str| -> Result<ServiceName, ClientError> {
            s.try_into().map_err(ipc("service name"))
        };
        let pubsub_taken = |e: &PublishSubscribeCreateError| {
            matches!(
                e,
                PublishSubscribeCreateError::AlreadyExists
                    | PublishSubscribeCreateError::IsBeingCreatedByAnotherInstance
            )
        };
        let event_taken = |e: &EventCreateError| {
            matches!(
                e,
                EventCreateError::AlreadyExists | EventCreateError::IsBeingCreatedByAnotherInstance
            )
        };
        let corr_svc =
            match services::corrections(node.service_builder(&sname(&names.corrections)?)).create()
            {
                Ok(s) => s,
                Err(e) if pubsub_taken(&e) => return Ok(None),
                Err(e) => {
                    return Err(ClientError::Ipc(format!(
                        "create {}: {e:?}",
                        names.corrections
                    )))
                }
            };
        let stats_svc = match services::stats(node.service_builder(&sname(&names.stats)?)).create()
        {
            Ok(s) => s,
            Err(e) if pubsub_taken(&e) => return Ok(None),
            Err(e) => return Err(ClientError::Ipc(format!("create {}: {e:?}", names.stats))),
        };
        let event = |name: &str| -> Result<Option<_>, ClientError> {
            match services::event(node.service_builder(&sname(name)?)).create() {
                Ok(s) => Ok(Some(s)),
                Err(e) if event_taken(&e) => Ok(None),
                Err(e) => Err(ClientError::Ipc(format!("create {name} (event): {e:?}"))),
            }
        };
        let Some(corr_event) = event(&names.corrections)? else {
            return Ok(None);
        };
        let Some(stats_event) = event(&names.stats)? else {
            return Ok(None);
        };
        let corr_sub = corr_svc
            .subscriber_builder()
            .create()
            .map_err(ipc("corrections subscriber"))?;
        let stats_sub = stats_svc
            .subscriber_builder()
            .create()
            .map_err(ipc("stats subscriber"))?;
        let corr_listen = corr_event
            .listener_builder()
            .create()
            .map_err(ipc("corrections listener"))?;
        let stats_listen = stats_event
            .listener_builder()
            .create()
            .map_err(ipc("stats listener"))?;
        Ok(Some(AnswerChannel {
            id,
            corr_svc,
            corr_sub,
            corr_listen,
            stats_sub,
            stats_listen,
            services: ChannelServices {
                _stats: stats_svc,
                _corr_event: corr_event,
                _stats_event: stats_event,
            },
        }))
    }
}

struct MeshInfo {
    generation: u64,
    vertices: usize,
    /// Sequence number of the last state sample published for this mesh.
    sequence: u32,
}

/// A connection to one session's daemon.
pub struct Client {
    session: String,
    options: ClientOptions,
    // Ports are dropped before the node (field order).
    mesh_pub: Publisher<ipc::Service, [u32], MeshHeader>,
    mesh_notify: Notifier<ipc::Service>,
    state_pub: Publisher<ipc::Service, [f32], StateHeader>,
    state_notify: Notifier<ipc::Service>,
    corr_sub: Subscriber<ipc::Service, [VertexCorrection], CorrectionsHeader>,
    corr_listen: Listener<ipc::Service>,
    stats_sub: Subscriber<ipc::Service, Stats, ()>,
    stats_listen: Listener<ipc::Service>,
    control_notify: Notifier<ipc::Service>,
    corr_svc: PubSubFactory<ipc::Service, [VertexCorrection], CorrectionsHeader>,
    /// The other services of the answer channel, held so they live as long as the client.
    _channel_services: ChannelServices,
    client_id: u32,
    /// The daemon's announcement service and this client's reader of it.
    daemon_svc: PubSubFactory<ipc::Service, DaemonInfo, ()>,
    daemon_sub: Subscriber<ipc::Service, DaemonInfo, ()>,
    /// The node that last announced itself as the session's daemon.
    daemon_node: Option<UniqueNodeId>,
    /// The corrections publisher last found to be on that node.
    daemon: Option<UniquePublisherId>,
    mesh: Option<MeshInfo>,
    next_generation: u64,
    /// `StateHeader::dt` of the frames published from now on.
    frame_dt: f32,
    epoch: Instant,
    _node: Node<ipc::Service>,
}

/// The node of `$publisher`, a live publisher of the publish-subscribe service `$svc`.
macro_rules! publisher_node {
    ($svc:expr, $publisher:expr) => {{
        let publisher: UniquePublisherId = $publisher;
        let mut node: Option<UniqueNodeId> = None;
        $svc.dynamic_config().list_publishers(|d| {
            if d.publisher_id == publisher {
                node = Some(d.node_id);
                CallbackProgression::Stop
            } else {
                CallbackProgression::Continue
            }
        });
        node
    }};
}

impl Client {
    /// Opens the services of `session`. Fails with [`ClientError::NoDaemon`] when no daemon
    /// serves it.
    pub fn connect(session: &str, options: ClientOptions) -> Result<Client, ClientError> {
        let names = ServiceNames::new(session)?;
        let node = NodeBuilder::new()
            .signal_handling_mode(SignalHandlingMode::Disabled)
            .create::<ipc::Service>()
            .map_err(ipc("create node"))?;
        let no_daemon = |e: String| ClientError::NoDaemon {
            session: session.to_string(),
            detail: e,
        };
        let full = |what: &str, e: String| ClientError::SessionFull {
            session: session.to_string(),
            detail: format!("{what}: {e}"),
        };
        let sname = |s: &str| -> Result<ServiceName, ClientError> {
            s.try_into().map_err(ipc("service name"))
        };
        let event = |name: &str| -> Result<_, ClientError> {
            services::event(node.service_builder(&sname(name)?))
                .open()
                .map_err(|e| match e {
                    EventOpenError::ExceedsMaxNumberOfNodes => full(name, format!("{e:?}")),
                    e => no_daemon(format!("{name}: {e:?}")),
                })
        };
        let mesh_svc = services::mesh(node.service_builder(&sname(&names.mesh)?))
            .open()
            .map_err(|e| match e {
                PublishSubscribeOpenError::ExceedsMaxNumberOfNodes => {
                    full(&names.mesh, format!("{e:?}"))
                }
                e => no_daemon(format!("mesh: {e:?}")),
            })?;
        let state_svc = services::state(node.service_builder(&sname(&names.state)?))
            .open()
            .map_err(|e| match e {
                PublishSubscribeOpenError::ExceedsMaxNumberOfNodes => {
                    full(&names.state, format!("{e:?}"))
                }
                e => no_daemon(format!("state: {e:?}")),
            })?;
        let daemon_svc = services::daemon(node.service_builder(&sname(&names.daemon)?))
            .open()
            .map_err(|e| match e {
                PublishSubscribeOpenError::ExceedsMaxNumberOfNodes => {
                    full(&names.daemon, format!("{e:?}"))
                }
                e => no_daemon(format!("daemon: {e:?}")),
            })?;
        let configs = SessionConfigs {
            mesh: mesh_svc.static_config(),
            state: state_svc.static_config(),
            daemon: daemon_svc.static_config(),
        };
        if let Some((service, detail)) = configs.mismatch(&names) {
            return Err(ClientError::ForeignSession {
                session: session.to_string(),
                service,
                detail: format!("has other limits than the protocol's ({detail})"),
            });
        }

        let hint = options.expected_vertices.max(1);
        let mesh_pub = mesh_svc
            .publisher_builder()
            .initial_max_slice_len(hint * 8)
            .allocation_strategy(AllocationStrategy::PowerOfTwo)
            .max_loaned_samples(1)
            .create()
            .map_err(|e| full(&names.mesh, format!("publisher: {e:?}")))?;
        let state_pub = state_svc
            .publisher_builder()
            .initial_max_slice_len(hint * 3)
            .allocation_strategy(AllocationStrategy::PowerOfTwo)
            .max_loaned_samples(1)
            .create()
            .map_err(|e| full(&names.state, format!("publisher: {e:?}")))?;
        let daemon_sub = daemon_svc
            .subscriber_builder()
            .create()
            .map_err(|e| full(&names.daemon, format!("subscriber: {e:?}")))?;
        let mesh_notify = event(&names.mesh)?
            .notifier_builder()
            .create()
            .map_err(ipc("mesh notifier"))?;
        let state_notify = event(&names.state)?
            .notifier_builder()
            .create()
            .map_err(ipc("state notifier"))?;
        let control_notify = event(&names.control)?
            .notifier_builder()
            .create()
            .map_err(ipc("control notifier"))?;
        let channel = AnswerChannel::create(&node, &names)?;
        // A generation unlikely to repeat across client restarts.
        let next_generation = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map(|d| d.as_nanos() as u64)
            .unwrap_or(1)
            | 1;
        Ok(Client {
            session: session.to_string(),
            options,
            mesh_pub,
            mesh_notify,
            state_pub,
            state_notify,
            corr_sub: channel.corr_sub,
            corr_listen: channel.corr_listen,
            stats_sub: channel.stats_sub,
            stats_listen: channel.stats_listen,
            control_notify,
            corr_svc: channel.corr_svc,
            _channel_services: channel.services,
            client_id: channel.id,
            daemon_svc,
            daemon_sub,
            daemon_node: None,
            daemon: None,
            mesh: None,
            next_generation,
            frame_dt: 0.0,
            epoch: Instant::now(),
            _node: node,
        })
    }

    /// This client's id in the session (its answer channel is
    /// `untangle_proto::ServiceNames::client` of it).
    pub fn client_id(&self) -> u32 {
        self.client_id
    }

    /// The session name.
    pub fn session(&self) -> &str {
        &self.session
    }

    /// The generation of the mesh last accepted.
    pub fn generation(&self) -> Option<u64> {
        self.mesh.as_ref().map(|m| m.generation)
    }

    /// Sends a mesh with one uv per vertex and waits for the daemon to accept it. It declares no
    /// masses: the corrections come in response units ([`Client::set_mesh_with`] declares them).
    pub fn set_mesh(
        &mut self,
        triangles: &[[u32; 3]],
        uvs: &[[f32; 2]],
    ) -> Result<(), ClientError> {
        self.send_mesh(uvs.len(), triangles, None, uvs, &Physics::default())
    }

    /// Like [`Client::set_mesh`], declaring the simulator's masses, time step and thickness, so
    /// the corrections come in physical units.
    pub fn set_mesh_with(
        &mut self,
        triangles: &[[u32; 3]],
        uvs: &[[f32; 2]],
        physics: &Physics,
    ) -> Result<(), ClientError> {
        self.send_mesh(uvs.len(), triangles, None, uvs, physics)
    }

    /// The time step (seconds) the frames published from now on declare (0: the mesh's).
    pub fn set_dt(&mut self, dt: f32) {
        self.frame_dt = dt;
    }

    /// Sends a mesh with per-corner uvs (`tri_uvs[t][k]` indexes `uvs`), so uv seams are kept.
    pub fn set_mesh_per_corner(
        &mut self,
        vertex_count: usize,
        triangles: &[[u32; 3]],
        tri_uvs: &[[u32; 3]],
        uvs: &[[f32; 2]],
    ) -> Result<(), ClientError> {
        self.set_mesh_per_corner_with(vertex_count, triangles, tri_uvs, uvs, &Physics::default())
    }

    /// Like [`Client::set_mesh_per_corner`], declaring the simulator's [`Physics`].
    pub fn set_mesh_per_corner_with(
        &mut self,
        vertex_count: usize,
        triangles: &[[u32; 3]],
        tri_uvs: &[[u32; 3]],
        uvs: &[[f32; 2]],
        physics: &Physics,
    ) -> Result<(), ClientError> {
        if tri_uvs.len() != triangles.len() {
            return Err(ClientError::BadInput(format!(
                "{} triangles but {} uv triples",
                triangles.len(),
                tri_uvs.len()
            )));
        }
        self.send_mesh(vertex_count, triangles, Some(tri_uvs), uvs, physics)
    }

    fn send_mesh(
        &mut self,
        vertex_count: usize,
        triangles: &[[u32; 3]],
        tri_uvs: Option<&[[u32; 3]]>,
        uvs: &[[f32; 2]],
        physics: &Physics,
    ) -> Result<(), ClientError> {
        let too_big = |what: &str, n: usize| {
            ClientError::BadInput(format!("{what} {n} does not fit the protocol's u32 counts"))
        };
        let nv = u32::try_from(vertex_count).map_err(|_| too_big("vertex count", vertex_count))?;
        let nt = u32::try_from(triangles.len())
            .map_err(|_| too_big("triangle count", triangles.len()))?;
        let nu = u32::try_from(uvs.len()).map_err(|_| too_big("uv count", uvs.len()))?;
        let generation = self.next_generation;
        self.next_generation = self.next_generation.wrapping_add(2).max(1);
        let mode = if tri_uvs.is_some() {
            uv_mode::PER_CORNER
        } else {
            uv_mode::PER_VERTEX
        };
        let mut header = MeshHeader::new(generation, nv, nt, nu, mode);
        let masses: &[f32] = match &physics.mass {
            Mass::Unknown => &[],
            Mass::Uniform(m) => {
                header.mass_mode = mass_mode::UNIFORM;
                header.mass = *m;
                &[]
            }
            Mass::PerVertex(m) => {
                if m.len() != vertex_count {
                    return Err(ClientError::BadInput(format!(
                        "{} masses for a mesh of {vertex_count} vertices",
                        m.len()
                    )));
                }
                header.mass_mode = mass_mode::PER_VERTEX;
                m
            }
        };
        header.dt = physics.dt;
        header.thickness = physics.thickness;
        header.self_contact = physics.self_contact.code();
        header.client_id = self.client_id;
        let words = header
            .payload_words()
            .ok_or_else(|| too_big("mesh size", triangles.len()))?;
        let mut sample = self
            .mesh_pub
            .loan_slice_uninit(words)
            .map_err(ipc("loan mesh sample"))?;
        *sample.user_header_mut() = header;
        let t3 = triangles.len() * 3;
        let c3 = if tri_uvs.is_some() { t3 } else { 0 };
        let u2 = 2 * uvs.len();
        let sample = sample.write_from_fn(|i| {
            if i < t3 {
                triangles[i / 3][i % 3]
            } else if i < t3 + c3 {
                let j = i - t3;
                tri_uvs.map_or(0, |c| c[j / 3][j % 3])
            } else if i < t3 + c3 + u2 {
                let j = i - t3 - c3;
                uvs[j / 2][j % 2].to_bits()
            } else {
                masses[i - t3 - c3 - u2].to_bits()
            }
        });
        self.drain_answers();
        sample.send().map_err(ipc("send mesh"))?;
        self.mesh_notify
            .notify_with_custom_event_id(EventId::new(event::MESH_SENT))
            .map_err(ipc("notify mesh"))?;
        self.mesh = None;
        let answer = self.wait_for(generation, None, "the mesh")?;
        if !answer.is_ok() {
            return Err(ClientError::MeshRejected {
                status: answer.status().map_or("unknown", |s| s.name()).to_string(),
                reason: answer.reason(),
            });
        }
        self.mesh = Some(MeshInfo {
            generation,
            vertices: vertex_count,
            sequence: 0,
        });
        Ok(())
    }

    fn next_sequence(&mut self) -> Result<(u64, usize, u32), ClientError> {
        let m = self.mesh.as_mut().ok_or(ClientError::NoMesh)?;
        m.sequence = m.sequence.checked_add(1).unwrap_or(1);
        Ok((m.generation, m.vertices, m.sequence))
    }

    fn now_ns(&self) -> u64 {
        self.epoch.elapsed().as_nanos() as u64
    }

    /// Publishes frame `frame` with the positions written by `fill` straight into the loaned
    /// shared memory (`fill` gets one `[x, y, z]` per vertex, zeroed), without waiting.
    pub fn publish_with<F: FnOnce(&mut [[f32; 3]])>(
        &mut self,
        frame: u64,
        fill: F,
    ) -> Result<(), ClientError> {
        let (generation, nv, seq) = self.next_sequence()?;
        let mut sample = self
            .state_pub
            .loan_slice_uninit(nv * 3)
            .map_err(ipc("loan state sample"))?;
        let mut header = StateHeader::new(generation, frame, nv as u32, seq, self.now_ns());
        header.dt = self.frame_dt;
        header.client_id = self.client_id;
        *sample.user_header_mut() = header;
        let mut sample = sample.write_from_fn(|_| 0.0);
        let flat: &mut [f32] = sample.payload_mut();
        let (chunks, _) = flat.as_chunks_mut::<3>();
        fill(chunks);
        self.send_state(sample)
    }

    /// Publishes frame `frame` with `positions` copied into the loaned sample, without waiting.
    pub fn publish(&mut self, frame: u64, positions: &[[f32; 3]]) -> Result<(), ClientError> {
        let (generation, nv, seq) = self.next_sequence()?;
        if positions.len() != nv {
            return Err(ClientError::BadInput(format!(
                "{} positions for a mesh of {nv} vertices",
                positions.len()
            )));
        }
        let mut sample = self
            .state_pub
            .loan_slice_uninit(nv * 3)
            .map_err(ipc("loan state sample"))?;
        let mut header = StateHeader::new(generation, frame, nv as u32, seq, self.now_ns());
        header.dt = self.frame_dt;
        header.client_id = self.client_id;
        *sample.user_header_mut() = header;
        let flat = positions.as_flattened();
        let sample = sample.write_from_slice(flat);
        self.send_state(sample)
    }

    fn send_state(
        &mut self,
        sample: iceoryx2::sample_mut::SampleMut<ipc::Service, [f32], StateHeader>,
    ) -> Result<(), ClientError> {
        sample.send().map_err(ipc("send state"))?;
        self.state_notify
            .notify_with_custom_event_id(EventId::new(event::STATE_SENT))
            .map_err(ipc("notify state"))?;
        Ok(())
    }

    /// Publishes frame `frame` and waits for its answer (at most the timeout).
    pub fn step(&mut self, frame: u64, positions: &[[f32; 3]]) -> Result<Answer, ClientError> {
        self.publish(frame, positions)?;
        self.wait(frame)
    }

    /// Like [`Client::step`], the positions written in place by `fill`.
    pub fn step_with<F: FnOnce(&mut [[f32; 3]])>(
        &mut self,
        frame: u64,
        fill: F,
    ) -> Result<Answer, ClientError> {
        self.publish_with(frame, fill)?;
        self.wait(frame)
    }

    /// Waits for the answer to frame `frame` of the current mesh. Answers to older frames are
    /// dropped; an answer to a newer frame (the daemon skipped this one) is returned instead.
    pub fn wait(&mut self, frame: u64) -> Result<Answer, ClientError> {
        let generation = self.generation().ok_or(ClientError::NoMesh)?;
        self.wait_for(generation, Some(frame), &format!("frame {frame}"))
    }

    fn drain_answers(&mut self) {
        while let Ok(Some(_)) = self.corr_sub.receive() {}
        let _ = self.corr_listen.try_wait(|_| {});
    }

    /// Waits for the answer to the mesh of `generation` (`frame` None) or to that frame (an
    /// answer to a later frame of the generation counts too: the daemon skipped this one).
    fn wait_for(
        &mut self,
        generation: u64,
        frame: Option<u64>,
        what: &str,
    ) -> Result<Answer, ClientError> {
        let deadline = Instant::now() + self.options.timeout;
        loop {
            while let Some(sample) = self
                .corr_sub
                .receive()
                .map_err(ipc("receive corrections"))?
            {
                if !self.is_daemons(sample.header().publisher_id()) {
                    continue;
                }
                let h = sample.user_header();
                let matches = h.generation == generation
                    && match frame {
                        None => h.answer == answer::MESH,
                        Some(f) => h.answer == answer::FRAME && h.frame >= f,
                    };
                if matches {
                    return Ok(Answer {
                        sample,
                        received: Instant::now(),
                    });
                }
            }
            let now = Instant::now();
            if now >= deadline {
                return Err(ClientError::Timeout {
                    session: self.session.clone(),
                    timeout: self.options.timeout,
                    what: what.to_string(),
                });
            }
            self.corr_listen
                .timed_wait(|_| {}, deadline - now)
                .map_err(ipc("wait for corrections"))?;
        }
    }

    /// Whether `publisher` is the daemon's: a publisher of the corrections service on the node
    /// that announced itself on `untangle/S/daemon` (looked up once per publisher; a restarted
    /// daemon announces itself again before it answers, and is found so).
    fn is_daemons(&mut self, publisher: UniquePublisherId) -> bool {
        if self.daemon == Some(publisher) {
            return true;
        }
        let Some(node) = publisher_node!(self.corr_svc, publisher) else {
            return false;
        };
        if self.daemon_node != Some(node) {
            self.read_announcements();
        }
        let believed = self.daemon_node == Some(node);
        if believed {
            self.daemon = Some(publisher);
        }
        believed
    }

    /// Takes the newest announcement of the daemon's node (of this protocol version) waiting.
    fn read_announcements(&mut self) {
        while let Ok(Some(sample)) = self.daemon_sub.receive() {
            if !sample.payload().is_current() {
                continue;
            }
            if let Some(node) = publisher_node!(self.daemon_svc, sample.header().publisher_id()) {
                self.daemon_node = Some(node);
            }
        }
    }

    /// Asks the daemon for its counters and waits for them.
    pub fn stats(&mut self) -> Result<Stats, ClientError> {
        while let Ok(Some(_)) = self.stats_sub.receive() {}
        let _ = self.stats_listen.try_wait(|_| {});
        self.control_notify
            .notify_with_custom_event_id(EventId::new(event::STATS_REQUEST))
            .map_err(ipc("notify control"))?;
        let deadline = Instant::now() + self.options.timeout;
        loop {
            if let Some(s) = self.stats_sub.receive().map_err(ipc("receive stats"))? {
                return Ok(*s.payload());
            }
            let now = Instant::now();
            if now >= deadline {
                return Err(ClientError::Timeout {
                    session: self.session.clone(),
                    timeout: self.options.timeout,
                    what: "the counters".to_string(),
                });
            }
            self.stats_listen
                .timed_wait(|_| {}, deadline - now)
                .map_err(ipc("wait for stats"))?;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `SelfContact` is this crate's name for the values of `untangle_proto::self_contact`: each
    /// maps to its constant and back, and no other value is taken.
    #[test]
    fn self_contact_is_the_protocols() {
        let pairs = [
            (SelfContact::Simulator, self_contact::SIMULATOR),
            (SelfContact::Daemon, self_contact::DAEMON),
        ];
        for (declared, wire) in pairs {
            assert_eq!(declared.code(), wire, "{declared:?}");
            assert_eq!(SelfContact::from_code(wire), Some(declared), "{wire}");
        }
        let known = pairs.map(|(_, w)| w);
        for code in 0..=known.iter().max().unwrap() + 8 {
            assert_eq!(
                SelfContact::from_code(code).is_some(),
                known.contains(&code),
                "code {code}"
            );
        }
        assert_eq!(SelfContact::from_code(u32::MAX), None);
        // The default is the protocol's default (`MeshHeader::new`).
        assert_eq!(
            SelfContact::default().code(),
            MeshHeader::new(1, 3, 1, 3, uv_mode::PER_VERTEX).self_contact
        );
    }
}
