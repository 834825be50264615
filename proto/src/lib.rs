//! Wire types of the `untangle` sidecar protocol over iceoryx2 `=0.10.0`.
//!
//! Every type here is `#[repr(C)]`, `ZeroCopySend` and carries an explicit `#[type_name]`, so a
//! client in another language can declare the same layout under the same name. `PROTOCOL.md`
//! beside this crate is the byte-level specification; this crate is its Rust transcription and
//! the single source the daemon and the Rust client share.
//!
//! # Services of a session `S`
//! | name | pattern | payload | user header | direction |
//! |---|---|---|---|---|
//! | `untangle/S/mesh` | pub/sub | `[u32]` | [`MeshHeader`] | clients -> daemon |
//! | `untangle/S/state` | pub/sub | `[f32]` | [`StateHeader`] | clients -> daemon |
//! | `untangle/S/client/C/corrections` | pub/sub | `[VertexCorrection]` | [`CorrectionsHeader`] | daemon -> client `C` |
//! | `untangle/S/client/C/stats` | pub/sub | [`Stats`] | none | daemon -> client `C` |
//! | same four names | event | - | - | wake-ups, ids in [`event`] |
//! | `untangle/S/control` | event | - | - | clients -> daemon ([`event::STATS_REQUEST`]) |
//! | `untangle/S/daemon` | pub/sub | [`DaemonInfo`] | none | daemon -> clients: who answers |
//!
//! One daemon serves many clients. The daemon creates the session's shared services (`mesh`,
//! `state`, `control`, `daemon`); each client creates its own answer channel, `untangle/S/client/C/...`
//! with `C` its client id ([`ClientNames`]), which its mesh and frames carry
//! ([`MeshHeader::client_id`]). Both sides build the services through `services` (one QoS).
//!
//! The default feature `ipc` brings iceoryx2 (the `ZeroCopySend` derives, `qos` and `services`);
//! without it the crate is the bare layouts and constants, with no dependency, for the engine.

#[cfg(feature = "ipc")]
use iceoryx2::prelude::ZeroCopySend;

#[cfg(feature = "ipc")]
pub mod qos;
#[cfg(feature = "ipc")]
pub mod services;

/// `b"UNTG"` read as a little-endian `u32`: the first four bytes of every header.
pub const MAGIC: u32 = u32::from_le_bytes(*b"UNTG");
/// The protocol version this crate speaks. A header with another version is rejected.
pub const PROTOCOL_VERSION: u32 = 5;
/// `frame` of the corrections sample that answers a mesh (its acknowledgement or rejection).
pub const MESH_ACK_FRAME: u64 = u64::MAX;
/// Length of [`CorrectionsHeader::reason`].
pub const REASON_LEN: usize = 128;
/// Number of path kinds, in this order: CLOSED, LL, BLI, BLB, BB, BI, II (the eighth slot of
/// [`CorrectionsHeader::path_counts`] is reserved and zero).
pub const PATH_KINDS: [&str; 7] = ["CLOSED", "LL", "BLI", "BLB", "BB", "BI", "II"];

/// How the uvs of a mesh are given ([`MeshHeader::uv_mode`]).
pub mod uv_mode {
    /// One uv per vertex (`uv_count == vertex_count`); a corner's uv is its vertex's. No seams.
    pub const PER_VERTEX: u32 = 0;
    /// A uv table of `uv_count` entries and three uv indices per triangle: seams are edges whose
    /// two triangles index different uvs at a shared vertex.
    pub const PER_CORNER: u32 = 1;
}

/// How the vertex masses of a mesh are given ([`MeshHeader::mass_mode`]).
pub mod mass_mode {
    /// No masses: the daemon answers in response units ([`super::units::RESPONSE`]).
    pub const NONE: u32 = 0;
    /// One mass for every vertex, in [`super::MeshHeader::mass`].
    pub const UNIFORM: u32 = 1;
    /// One mass per vertex: `vertex_count` IEEE-754 `f32` bit patterns after the uvs in the mesh
    /// payload. `0` marks a pinned or kinematic vertex (never moved by a correction).
    pub const PER_VERTEX: u32 = 2;
}

/// Who keeps the cloth from passing through itself ([`MeshHeader::self_contact`]).
pub mod self_contact {
    /// The simulator has cloth-cloth (self-)collision of its own; the daemon only untangles
    /// what got past it.
    pub const SIMULATOR: u32 = 0;
    /// The simulator has no self-collision: besides untangling, the daemon pushes apart vertices
    /// about to come closer to a triangle of the cloth than the thickness
    /// ([`super::MeshHeader::thickness`], or a fraction of the local edge length when it is 0).
    /// [`super::CorrectionsHeader::kept_apart`] counts them.
    pub const DAEMON: u32 = 1;
}

/// What the corrections of an answer are measured in ([`CorrectionsHeader::units`]).
pub mod units {
    /// Masses or the time step unknown: `force` is `stiffness x distance` capped at
    /// `max_force` (response units), `velocity` is zero, `displacement` is the direct-separation
    /// suggestion (world units).
    pub const RESPONSE: u32 = 0;
    /// Masses and time step known: `force` (mass unit x world unit / s^2) applied for one step,
    /// `velocity` (world unit / s) and `displacement` (world unit) are the same correction in the
    /// quantity each kind of integrator takes.
    pub const PHYSICAL: u32 = 1;
}

/// Event ids. Each id is used on exactly one event service (named in its doc).
pub mod event {
    /// On `untangle/S/mesh`: a client published a mesh.
    pub const MESH_SENT: usize = 1;
    /// On `untangle/S/state`: a client published a state frame.
    pub const STATE_SENT: usize = 2;
    /// On `untangle/S/client/C/corrections`: the daemon published a corrections sample.
    pub const CORRECTIONS_SENT: usize = 3;
    /// On `untangle/S/control`: a client asks for the counters.
    pub const STATS_REQUEST: usize = 4;
    /// On `untangle/S/client/C/stats`: the daemon published the counters.
    pub const STATS_SENT: usize = 5;
    /// The largest id (the event services' `event_id_max_value`).
    pub const MAX: usize = 7;
}

/// Per-vertex flag bits of [`VertexCorrection::flags`]. **Any nonzero value means: switch
/// continuous collision detection off for this vertex this step**, so wrong-side cloth can pass
/// back through the cloth it is tangled with. The bits say why.
pub mod flags {
    /// The vertex lies in an inside region (the wrong-side cloth).
    pub const INSIDE: u32 = 1 << 0;
    /// The vertex is in the band around an intersection line.
    pub const NEAR_PATH: u32 = 1 << 1;
    /// The vertex receives a boundary-push force (a BI/BI pair).
    pub const BOUNDARY_PUSH: u32 = 1 << 2;
    /// The vertex belonged to a path that cleared a few frames ago: it is held apart from the
    /// sheet it crossed (CCD stays off, a small separating push) until the two are a thickness
    /// apart, so the cleared tangle does not snap back.
    pub const SETTLING: u32 = 1 << 3;
    /// Whether `flags` asks for CCD to be switched off.
    pub fn ccd_off(flags: u32) -> bool {
        flags != 0
    }
}

/// What a corrections sample answers ([`CorrectionsHeader::answer`]). A client tells a mesh's
/// answer from a frame's by this field, not by the frame number.
pub mod answer {
    /// The answer to a frame (`frame` is the frame's number).
    pub const FRAME: u32 = 1;
    /// The answer to a mesh: its acknowledgement or rejection (`frame` is
    /// [`MESH_ACK_FRAME`](crate::MESH_ACK_FRAME)).
    pub const MESH: u32 = 2;
}

/// Slots of [`CorrectionsHeader::timings_ms`], in milliseconds.
pub mod timing {
    /// The positions widened, checked for NaN and infinities and, when they moved, for
    /// zero-area triangles.
    pub const LOAD: usize = 0;
    /// The broad phase of the analysis.
    pub const BROAD_PHASE: usize = 1;
    /// Exact triangle/triangle tests.
    pub const NARROW_PHASE: usize = 2;
    /// Segments chained into paths and classified.
    pub const PATHS: usize = 3;
    /// Inside regions.
    pub const REGIONS: usize = 4;
    /// The response (corrections and flags).
    pub const RESPONSE: usize = 5;
    /// The analysis from load to regions.
    pub const ANALYSIS_TOTAL: usize = 6;
    /// From before the frame is received until the answer is written, just before it is sent.
    pub const DAEMON_TOTAL: usize = 7;
    /// The slots' names, by index (as the Python client reports them).
    pub const NAMES: [&str; 8] = [
        "load",
        "broad_phase",
        "narrow_phase",
        "paths",
        "regions",
        "response",
        "analysis_total",
        "daemon_total",
    ];
}

/// Status of a corrections sample ([`CorrectionsHeader::status`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[repr(u32)]
pub enum Status {
    /// The frame was analysed; the payload holds one correction per vertex.
    Ok = 0,
    /// The header's `magic` is not [`MAGIC`].
    BadMagic = 1,
    /// The header's `version` is not [`PROTOCOL_VERSION`].
    BadVersion = 2,
    /// The frame's `generation` is not the mesh generation the daemon holds (send the mesh).
    UnknownGeneration = 3,
    /// The frame's `vertex_count` differs from its mesh's.
    VertexCountMismatch = 4,
    /// The payload length does not match the counts in the header.
    PayloadSizeMismatch = 5,
    /// A position or uv is NaN or infinite.
    NonFinite = 6,
    /// A triangle (or corner uv) index is out of range.
    IndexOutOfRange = 7,
    /// The mesh exceeds the daemon's configured size limits.
    MeshTooLarge = 8,
    /// The mesh is not a valid cloth mesh (empty, zero-area triangle, repeated corner, ...).
    InvalidMesh = 9,
    /// The analysis or response failed on this frame.
    AnalysisFailed = 10,
    /// The header's `uv_mode` is unknown.
    BadUvMode = 11,
    /// A mass, the time step or the thickness is out of range, or `mass_mode` or
    /// `self_contact` is unknown.
    BadPhysics = 12,
    /// The mesh's `generation` is 0, which stands for "none held": pick a nonzero one.
    BadGeneration = 13,
    /// The daemon serves as many clients as its `max_clients` setting allows.
    TooManyClients = 14,
}

impl Status {
    /// Every status, by code.
    pub const ALL: [Status; 15] = [
        Status::Ok,
        Status::BadMagic,
        Status::BadVersion,
        Status::UnknownGeneration,
        Status::VertexCountMismatch,
        Status::PayloadSizeMismatch,
        Status::NonFinite,
        Status::IndexOutOfRange,
        Status::MeshTooLarge,
        Status::InvalidMesh,
        Status::AnalysisFailed,
        Status::BadUvMode,
        Status::BadPhysics,
        Status::BadGeneration,
        Status::TooManyClients,
    ];

    /// The status of wire code `code`, if known.
    pub fn from_code(code: u32) -> Option<Status> {
        Status::ALL.get(code as usize).copied()
    }

    /// The wire code.
    pub fn code(self) -> u32 {
        self as u32
    }

    /// The protocol's name of the status (`"ok"`, `"bad_magic"`, ...), as clients report it.
    pub fn name(self) -> &'static str {
        match self {
            Status::Ok => "ok",
            Status::BadMagic => "bad_magic",
            Status::BadVersion => "bad_version",
            Status::UnknownGeneration => "unknown_generation",
            Status::VertexCountMismatch => "vertex_count_mismatch",
            Status::PayloadSizeMismatch => "payload_size_mismatch",
            Status::NonFinite => "non_finite",
            Status::IndexOutOfRange => "index_out_of_range",
            Status::MeshTooLarge => "mesh_too_large",
            Status::InvalidMesh => "invalid_mesh",
            Status::AnalysisFailed => "analysis_failed",
            Status::BadUvMode => "bad_uv_mode",
            Status::BadPhysics => "bad_physics",
            Status::BadGeneration => "bad_generation",
            Status::TooManyClients => "too_many_clients",
        }
    }
}

/// Header of a mesh sample on `untangle/S/mesh` (64 bytes).
///
/// The payload is `[u32]`: `3 * triangle_count` vertex indices, then (per-corner uvs only)
/// `3 * triangle_count` uv indices, then `2 * uv_count` uv coordinates as IEEE-754 `f32` bit
/// patterns, then (per-vertex masses only) `vertex_count` masses as `f32` bit patterns.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[cfg_attr(
    feature = "ipc",
    derive(ZeroCopySend),
    type_name("untangle::MeshHeader")
)]
#[repr(C)]
pub struct MeshHeader {
    pub magic: u32,
    pub version: u32,
    /// The mesh generation this sample defines; chosen by the client, nonzero, new per mesh.
    pub generation: u64,
    /// The first frame number that will use this mesh (informational).
    pub frame: u64,
    pub vertex_count: u32,
    pub triangle_count: u32,
    pub uv_count: u32,
    /// [`uv_mode::PER_VERTEX`] or [`uv_mode::PER_CORNER`].
    pub uv_mode: u32,
    /// [`mass_mode::NONE`], [`mass_mode::UNIFORM`] or [`mass_mode::PER_VERTEX`].
    pub mass_mode: u32,
    /// The mass of every vertex with [`mass_mode::UNIFORM`] (the mesh's mass unit, > 0);
    /// ignored otherwise.
    pub mass: f32,
    /// The simulator's time step in seconds (0: not given; a frame may give its own).
    pub dt: f32,
    /// The simulator's collision thickness in world units (0: not given).
    pub thickness: f32,
    /// [`self_contact::SIMULATOR`] or [`self_contact::DAEMON`].
    pub self_contact: u32,
    /// The sending client's id (nonzero): its answers go to [`ClientNames`] of this id.
    pub client_id: u32,
}

impl MeshHeader {
    /// A header with magic and version set, no masses, time step or thickness, and
    /// [`self_contact::SIMULATOR`].
    pub fn new(
        generation: u64,
        vertex_count: u32,
        triangle_count: u32,
        uv_count: u32,
        uv_mode: u32,
    ) -> Self {
        MeshHeader {
            magic: MAGIC,
            version: PROTOCOL_VERSION,
            generation,
            frame: 0,
            vertex_count,
            triangle_count,
            uv_count,
            uv_mode,
            mass_mode: mass_mode::NONE,
            mass: 0.0,
            dt: 0.0,
            thickness: 0.0,
            self_contact: self_contact::SIMULATOR,
            client_id: 0,
        }
    }

    /// Payload length in `u32` words the header implies, or `None` on overflow / unknown mode.
    pub fn payload_words(&self) -> Option<usize> {
        let t = self.triangle_count as usize;
        let tri_words = t.checked_mul(3)?;
        let corner_words = match self.uv_mode {
            uv_mode::PER_VERTEX => 0,
            uv_mode::PER_CORNER => tri_words,
            _ => return None,
        };
        let mass_words = match self.mass_mode {
            mass_mode::NONE | mass_mode::UNIFORM => 0,
            mass_mode::PER_VERTEX => self.vertex_count as usize,
            _ => return None,
        };
        let uv_words = (self.uv_count as usize).checked_mul(2)?;
        tri_words
            .checked_add(corner_words)?
            .checked_add(uv_words)?
            .checked_add(mass_words)
    }
}

/// Header of a state sample on `untangle/S/state` (48 bytes). The payload is `[f32]` of length
/// `3 * vertex_count`: x, y, z of each vertex.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[cfg_attr(
    feature = "ipc",
    derive(ZeroCopySend),
    type_name("untangle::StateHeader")
)]
#[repr(C)]
pub struct StateHeader {
    pub magic: u32,
    pub version: u32,
    /// The mesh generation the positions belong to.
    pub generation: u64,
    /// Frame number, chosen by the client, increasing.
    pub frame: u64,
    pub vertex_count: u32,
    /// 1 for the first state sample published after the mesh, +1 for each one after it (wraps
    /// to 1). The daemon counts the gaps as skipped frames (samples overwritten in its buffer).
    /// 0: not numbered, gaps are not counted.
    pub sequence: u32,
    /// The client's clock when it published (any epoch); echoed in the corrections.
    pub client_time_ns: u64,
    /// The time step in seconds that follows these positions (0: the mesh's
    /// [`MeshHeader::dt`]).
    pub dt: f32,
    /// The sending client's id, as in its [`MeshHeader::client_id`].
    pub client_id: u32,
}

impl StateHeader {
    /// A header with magic and version set.
    pub fn new(
        generation: u64,
        frame: u64,
        vertex_count: u32,
        sequence: u32,
        client_time_ns: u64,
    ) -> Self {
        StateHeader {
            magic: MAGIC,
            version: PROTOCOL_VERSION,
            generation,
            frame,
            vertex_count,
            sequence,
            client_time_ns,
            dt: 0.0,
            client_id: 0,
        }
    }
}

/// The correction of one vertex (40 bytes), element of the corrections payload. With
/// [`units::PHYSICAL`] the three vectors are one correction: `force = mass * velocity / dt`,
/// `displacement = velocity * dt`; a simulator applies the one its integrator takes, once.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[cfg_attr(
    feature = "ipc",
    derive(ZeroCopySend),
    type_name("untangle::VertexCorrection")
)]
#[repr(C)]
pub struct VertexCorrection {
    /// Force to add to the vertex for this one step.
    pub force: [f32; 3],
    /// Velocity change to add this step (zero with [`units::RESPONSE`]).
    pub velocity: [f32; 3],
    /// Position change to add this step (world units).
    pub displacement: [f32; 3],
    /// Bits of [`flags`].
    pub flags: u32,
}

/// Header of a corrections sample on `untangle/S/client/C/corrections` (352 bytes).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(
    feature = "ipc",
    derive(ZeroCopySend),
    type_name("untangle::CorrectionsHeader")
)]
#[repr(C)]
pub struct CorrectionsHeader {
    pub magic: u32,
    pub version: u32,
    /// The generation of the frame (or mesh) answered.
    pub generation: u64,
    /// The frame answered, or [`MESH_ACK_FRAME`] for the answer to a mesh.
    pub frame: u64,
    /// A [`Status`] code.
    pub status: u32,
    /// Number of [`VertexCorrection`]s in the payload (0 unless the status is ok).
    pub vertex_count: u32,
    /// Intersecting triangle pairs found.
    pub intersecting_pairs: u32,
    /// Intersection segments found.
    pub segments: u32,
    /// Paths of each kind, in [`PATH_KINDS`] order; slot 7 reserved.
    pub path_counts: [u32; 8],
    /// Vertices with nonzero flags.
    pub flagged_vertices: u32,
    /// Length in bytes of the UTF-8 text in `reason`.
    pub reason_len: u32,
    /// [`StateHeader::client_time_ns`] of the frame answered (0 for a mesh answer).
    pub client_time_ns: u64,
    /// Frames the daemon has skipped so far in this session (newest frame wins).
    pub frames_skipped: u64,
    /// Milliseconds: load (positions widened and checked), broad phase, narrow phase, paths,
    /// regions, response, analysis total, daemon total (from before the frame is received until
    /// this sample is written, just before it is sent).
    pub timings_ms: [f32; 8],
    /// Why the status is not ok: UTF-8, `reason_len` bytes, zero padded.
    pub reason: [u8; REASON_LEN],
    /// [`units::RESPONSE`] or [`units::PHYSICAL`]: what the corrections are measured in.
    pub units: u32,
    /// The time step (seconds) the corrections were computed for (0 with [`units::RESPONSE`]).
    pub dt: f32,
    /// Paths of this frame that continue a path of an earlier frame.
    pub tracked_paths: u32,
    /// Paths that are smaller than when last seen.
    pub shrinking_paths: u32,
    /// Paths that are not smaller than when last seen (their gain rises).
    pub stalled_paths: u32,
    /// Frames the oldest path of this frame has lived.
    pub oldest_path_frames: u32,
    /// Vertices of cleared paths still held apart (flags and a separating push).
    pub settling_vertices: u32,
    /// The largest correction of this answer, in local edge lengths (the step bound caps it).
    pub max_step: f32,
    /// Vertices the daemon pushed apart this frame to keep the cloth from passing through
    /// itself (only with [`self_contact::DAEMON`]; 0 otherwise).
    pub kept_apart: u32,
    /// What this sample answers: [`answer::FRAME`] or [`answer::MESH`] (never 0).
    pub answer: u32,
    /// Reserved, zero.
    pub reserved: [u64; 7],
}

impl Default for CorrectionsHeader {
    fn default() -> Self {
        CorrectionsHeader {
            magic: MAGIC,
            version: PROTOCOL_VERSION,
            generation: 0,
            frame: 0,
            status: 0,
            vertex_count: 0,
            intersecting_pairs: 0,
            segments: 0,
            path_counts: [0; 8],
            flagged_vertices: 0,
            reason_len: 0,
            client_time_ns: 0,
            frames_skipped: 0,
            timings_ms: [0.0; 8],
            reason: [0; REASON_LEN],
            units: units::RESPONSE,
            dt: 0.0,
            tracked_paths: 0,
            shrinking_paths: 0,
            stalled_paths: 0,
            oldest_path_frames: 0,
            settling_vertices: 0,
            max_step: 0.0,
            kept_apart: 0,
            answer: answer::FRAME,
            reserved: [0; 7],
        }
    }
}

/// `text` as [`CorrectionsHeader::set_reason`] stores it: whole if it fits in [`REASON_LEN`]
/// bytes, else its longest prefix of whole words that fits with "..." after it.
pub fn fit_reason(text: &str) -> std::borrow::Cow<'_, str> {
    if text.len() <= REASON_LEN {
        return text.into();
    }
    const MORE: &str = "...";
    let room = REASON_LEN - MORE.len();
    // The last whitespace at or before `room` ends the last whole word that fits.
    let mut end = room;
    while !text.is_char_boundary(end) {
        end -= 1;
    }
    let head = &text[..end];
    let head = if text[end..].starts_with(char::is_whitespace) {
        head
    } else {
        head.rfind(char::is_whitespace).map_or(head, |i| &head[..i])
    };
    let head =
        head.trim_end_matches(|c: char| c.is_whitespace() || c == ',' || c == ';' || c == ':');
    format!("{head}{MORE}").into()
}

impl CorrectionsHeader {
    /// Sets the reason text. A text longer than [`REASON_LEN`] bytes is cut after its last whole
    /// word that fits with a closing "...", never inside a word or a character.
    pub fn set_reason(&mut self, text: &str) {
        let cut = fit_reason(text);
        self.reason = [0; REASON_LEN];
        self.reason[..cut.len()].copy_from_slice(cut.as_bytes());
        self.reason_len = cut.len() as u32;
    }

    /// The reason text (lossy on invalid UTF-8).
    pub fn reason(&self) -> String {
        let n = (self.reason_len as usize).min(REASON_LEN);
        String::from_utf8_lossy(&self.reason[..n]).into_owned()
    }

    /// The status, if the code is known.
    pub fn status(&self) -> Option<Status> {
        Status::from_code(self.status)
    }
}

/// A client's counters, on `untangle/S/client/C/stats` (96 bytes), published on
/// [`event::STATS_REQUEST`] and when the daemon shuts down.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[cfg_attr(feature = "ipc", derive(ZeroCopySend), type_name("untangle::Stats"))]
#[repr(C)]
pub struct Stats {
    pub magic: u32,
    pub version: u32,
    /// The mesh generation held (0: none).
    pub generation: u64,
    /// The last frame answered.
    pub frame: u64,
    /// State samples received.
    pub frames_in: u64,
    /// Frames answered with status ok.
    pub answered: u64,
    /// Frames dropped because a newer one was waiting.
    pub skipped: u64,
    /// Frames answered with an error status.
    pub bad: u64,
    /// Mesh samples received.
    pub meshes_in: u64,
    /// Meshes rejected.
    pub meshes_bad: u64,
    /// Dead nodes removed by the periodic cleanup.
    pub dead_nodes_cleaned: u64,
    /// Milliseconds since the daemon started.
    pub uptime_ms: u64,
    /// Reserved, zero.
    pub reserved: u64,
}

/// The daemon's announcement on `untangle/S/daemon` (16 bytes): the service admits one
/// publisher, the daemon's, so the node that sent this sample is the node whose answers a client
/// believes. Sent when the daemon starts and each time it takes a client's answer channel (history
/// 1, so a late subscriber gets the last one too).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(
    feature = "ipc",
    derive(ZeroCopySend),
    type_name("untangle::DaemonInfo")
)]
#[repr(C)]
pub struct DaemonInfo {
    pub magic: u32,
    pub version: u32,
    /// The most clients the daemon serves at a time (its `max_clients` setting).
    pub max_clients: u32,
    /// Reserved, zero.
    pub reserved: u32,
}

impl DaemonInfo {
    /// The announcement of a daemon of this protocol version serving up to `max_clients`.
    pub fn new(max_clients: u32) -> Self {
        DaemonInfo {
            magic: MAGIC,
            version: PROTOCOL_VERSION,
            max_clients,
            reserved: 0,
        }
    }

    /// Whether the magic and version are this crate's.
    pub fn is_current(&self) -> bool {
        self.magic == MAGIC && self.version == PROTOCOL_VERSION
    }
}

/// Names of a session's shared services (the daemon creates them).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ServiceNames {
    pub mesh: String,
    pub state: String,
    pub control: String,
    /// `untangle/S/daemon`: the daemon's announcement ([`DaemonInfo`]).
    pub daemon: String,
    session: String,
}

/// Names of one client's answer channel in a session (the client creates them):
/// `untangle/S/client/C/corrections` and `.../stats`, `C` the client id as 8 lowercase hex
/// digits.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ClientNames {
    pub corrections: String,
    pub stats: String,
}

/// Why a session name is not usable.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BadSessionName(pub String);

impl std::fmt::Display for BadSessionName {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "bad session name `{}`: use 1 to 64 characters from A-Z a-z 0-9 - _ .",
            self.0
        )
    }
}

impl std::error::Error for BadSessionName {}

impl ServiceNames {
    /// The names of session `session` (1 to 64 characters of `[A-Za-z0-9_.-]`).
    pub fn new(session: &str) -> Result<Self, BadSessionName> {
        let ok = !session.is_empty()
            && session.len() <= 64
            && session
                .bytes()
                .all(|b| b.is_ascii_alphanumeric() || b == b'-' || b == b'_' || b == b'.');
        if !ok {
            return Err(BadSessionName(session.to_string()));
        }
        let n = |s: &str| format!("untangle/{session}/{s}");
        Ok(ServiceNames {
            mesh: n("mesh"),
            state: n("state"),
            control: n("control"),
            daemon: n("daemon"),
            session: session.to_string(),
        })
    }

    /// The session name.
    pub fn session(&self) -> &str {
        &self.session
    }

    /// The answer channel of client `client_id`.
    pub fn client(&self, client_id: u32) -> ClientNames {
        let n = |s: &str| format!("untangle/{}/client/{client_id:08x}/{s}", self.session);
        ClientNames {
            corrections: n("corrections"),
            stats: n("stats"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::mem::{align_of, size_of};

    #[test]
    fn layouts_match_protocol_md() {
        assert_eq!(size_of::<MeshHeader>(), 64);
        assert_eq!(std::mem::offset_of!(MeshHeader, mass_mode), 40);
        assert_eq!(std::mem::offset_of!(MeshHeader, thickness), 52);
        assert_eq!(std::mem::offset_of!(MeshHeader, self_contact), 56);
        assert_eq!(std::mem::offset_of!(MeshHeader, client_id), 60);
        assert_eq!(std::mem::offset_of!(StateHeader, client_id), 44);
        assert_eq!(size_of::<StateHeader>(), 48);
        assert_eq!(std::mem::offset_of!(StateHeader, dt), 40);
        assert_eq!(size_of::<VertexCorrection>(), 40);
        assert_eq!(std::mem::offset_of!(VertexCorrection, velocity), 12);
        assert_eq!(std::mem::offset_of!(VertexCorrection, flags), 36);
        assert_eq!(std::mem::offset_of!(CorrectionsHeader, units), 256);
        assert_eq!(std::mem::offset_of!(CorrectionsHeader, max_step), 284);
        assert_eq!(std::mem::offset_of!(CorrectionsHeader, kept_apart), 288);
        assert_eq!(std::mem::offset_of!(CorrectionsHeader, answer), 292);
        assert_eq!(std::mem::offset_of!(CorrectionsHeader, reserved), 296);
        assert_eq!(align_of::<VertexCorrection>(), 4);
        assert_eq!(size_of::<CorrectionsHeader>(), 352);
        assert_eq!(size_of::<Stats>(), 96);
        assert_eq!(size_of::<DaemonInfo>(), 16);
        assert_eq!(std::mem::offset_of!(DaemonInfo, max_clients), 8);
        assert_eq!(std::mem::offset_of!(CorrectionsHeader, timings_ms), 96);
        assert_eq!(std::mem::offset_of!(CorrectionsHeader, reason), 128);
        assert_eq!(MAGIC.to_le_bytes(), *b"UNTG");
    }

    #[test]
    fn reason_is_cut_after_a_whole_word() {
        let mut h = CorrectionsHeader::default();
        let words = "the quick brown fox jumps over ".repeat(8);
        h.set_reason(&words);
        let r = h.reason();
        assert!(r.len() <= REASON_LEN && r.ends_with("..."), "{r}");
        let body = r.trim_end_matches("...");
        assert!(
            words.starts_with(body) && words[body.len()..].starts_with(' '),
            "{r}"
        );
        assert!(body.len() + 3 > REASON_LEN - 10, "cut too early: {r}");
        h.set_reason("short");
        assert_eq!(h.reason(), "short");
        let exact = "x".repeat(REASON_LEN);
        h.set_reason(&exact);
        assert_eq!(h.reason(), exact);
        // One word longer than the field: cut on a character boundary.
        h.set_reason(&"é".repeat(100));
        assert_eq!(h.reason(), format!("{}...", "é".repeat(62)));
    }

    #[test]
    fn session_names_are_checked() {
        assert!(ServiceNames::new("demo-1.a_b").is_ok());
        assert!(ServiceNames::new("").is_err());
        assert!(ServiceNames::new("a/b").is_err());
        assert_eq!(ServiceNames::new("s").unwrap().state, "untangle/s/state");
        assert_eq!(
            ServiceNames::new("s").unwrap().client(0xab).corrections,
            "untangle/s/client/000000ab/corrections"
        );
    }

    #[test]
    fn status_codes_round_trip() {
        for s in Status::ALL {
            assert_eq!(Status::from_code(s.code()), Some(s));
        }
        assert_eq!(Status::from_code(999), None);
    }

    #[test]
    fn mesh_payload_words() {
        let h = MeshHeader::new(1, 4, 2, 4, uv_mode::PER_VERTEX);
        assert_eq!(h.payload_words(), Some(6 + 8));
        let h = MeshHeader::new(1, 4, 2, 6, uv_mode::PER_CORNER);
        assert_eq!(h.payload_words(), Some(12 + 12));
        let h = MeshHeader::new(1, 4, 2, 6, 7);
        assert_eq!(h.payload_words(), None);
        let mut h = MeshHeader::new(1, 4, 2, 4, uv_mode::PER_VERTEX);
        h.mass_mode = mass_mode::PER_VERTEX;
        assert_eq!(h.payload_words(), Some(6 + 8 + 4));
        h.mass_mode = mass_mode::UNIFORM;
        assert_eq!(h.payload_words(), Some(6 + 8));
        h.mass_mode = 3;
        assert_eq!(h.payload_words(), None);
    }
}
