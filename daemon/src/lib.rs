//! `untangle-daemon`: the sidecar daemon behind `untangle serve`, over iceoryx2.
//!
//! Simulators (any language; see `proto/PROTOCOL.md`), many at once on one session, send their
//! mesh once per generation and their positions every frame; the daemon checks each frame's
//! header and hands its positions, where they lie in shared memory, to that client's own
//! [`FrameProcessor`] (the analysis loads, checks and compares them with the last frame itself,
//! then the response runs), which keeps per-mesh state between frames; the daemon publishes the
//! per-vertex corrections back on the client's own answer channel. One file a part:
//! - [`settings`]: limits and intervals, loadable from TOML.
//! - `ports`: the shared services the daemon creates, its ports on them, and its ports on each
//!   client's answer channel.
//! - `frame_loop`: the WaitSet loop (mesh, state, control events and a housekeeping interval),
//!   the clients, and the rounds that answer each client's newest frame on the rayon pool.
//! - `session`: the mesh generation held, its topology and reused buffers.
//! - `validate_frame`: header, limit, payload and finiteness checks, each mapped to a status
//!   (re-exported, so the fuzz targets in `fuzz/` can drive them directly).
//! - `counters`: frames in, answered, skipped, bad.
//! - `process`: the load + analysis + response seam.
//! - `write_corrections`: the processor's sparse corrections into recycled shared-memory samples.
//! - `shutdown`: a shutdown flag passed in (signals stop it too).
//! - `logging`: `RUST_LOG`-driven tracing, with iceoryx2's log routed into it.

mod counters;
mod frame_loop;
mod logging;
mod ports;
mod process;
mod session;
pub mod settings;
mod shutdown;
mod validate_frame;
mod write_corrections;

pub use counters::Counters;
pub use frame_loop::serve;
pub use logging::init_tracing;
pub use process::{FrameOutput, FrameProcessor, FrameTimings, GiaProcessor, NullProcessor};
pub use settings::{Limits, ServeSettings, SettingsError};
pub use shutdown::Shutdown;
pub use validate_frame::{check_finite, check_state, check_tag, decode_mesh, FrameError};

/// Why the daemon could not start or had to stop.
#[derive(Debug, thiserror::Error)]
pub enum ServeError {
    #[error(transparent)]
    BadSession(#[from] untangle_proto::BadSessionName),
    #[error("cannot create service {service}: {detail} (is another daemon serving this session? stop it, or pick another --session)")]
    Create { service: String, detail: String },
    #[error("iceoryx2: {0}")]
    Ipc(String),
    #[error(transparent)]
    Settings(#[from] SettingsError),
}
