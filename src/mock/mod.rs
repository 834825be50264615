//! The bundled mock publisher: a small cloth simulator of its own that tangles by itself,
//! coupled to the daemon through `untangle-client` like any external simulator.
//!
//! - `cloth`: the position-based cloth (gravity, a sphere, vertex-triangle self-collision
//!   switched on after the drop that tangles it, honouring the daemon's flags per pair).
//! - `scene`: its scenes.
//! - `run`: the coupled loop.
//! - `in_process`: the same loop with the daemon's processor in this process (for sweeps).
//! - `summary`: per-frame lines and the summary.
//! - `record`: bincode 2 recordings of a stream, for `demo --record` and `replay`.

mod cloth;
mod in_process;
mod record;
mod run;
mod scene;
mod summary;

pub use cloth::{Cloth, ClothSettings, External};
pub use in_process::{
    declared_physics, run_in_process, run_in_process_with, InProcessError, InProcessOptions,
};
pub use record::{read_recording, Record, RecordError, Recorder, RECORDING_MAGIC};
pub use run::{connect_with_retry, run_mock, MockError, MockOptions};
pub use scene::{
    build as build_scene, build_with as build_scene_with, MockScene, MockSceneError, MOCK_SCENES,
};
pub use summary::{percentile, FrameLine, Summary, SummaryBuilder};
