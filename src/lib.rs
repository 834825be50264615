//! `untangle`: the command line, the bundled mock simulator and the renderer, over the engine and
//! the daemon.
//!
//! # Layout
//! The workspace is split by layer; a frame's data flows one way through it (frame -> analysis ->
//! response -> publish), none reaching back:
//!
//! - `untangle-proto` (`proto/`): the wire: `#[repr(C)]` headers and records, flag bits, status
//!   codes, timing slots and service names. The one definition every client and the daemon use.
//! - `untangle-engine` (`engine/`): the analysis and the response, with no IPC: [`mesh`] (the
//!   cloth, its validation and topology), [`io`] (OBJ/PLY and the JSON report), [`gia`] (the
//!   global intersection analysis, one file a stage), [`response`] (correspondence, targets,
//!   corrections, CCD masks, the layer keeper), [`resolve`] (offline untangling) and
//!   [`scenes`] (built-in tangled meshes of every path kind, for tests, benchmarks and the demo).
//!   A simulator can embed it in its own process.
//! - `untangle-daemon` (`daemon/`, re-exported as [`serve`]): `untangle serve` over iceoryx2:
//!   ports, frame validation, the per-mesh state, the frame loop, corrections into shared memory.
//! - `untangle-client` (`clients/rust`), `clients/c`, `clients/python`: the simulator's side.
//! - this crate: [`cli`] (one file a subcommand; `src/main.rs` only parses and dispatches),
//!   [`mock`] (the bundled mock publisher, a small cloth simulator coupled like an external one)
//!   [`render`] (pictures) and [`view`] (the live view in a Rerun viewer, with the `rerun`
//!   feature).
pub mod cli;
pub mod mock;
pub mod render;
pub mod view;

pub use untangle_daemon as serve;
pub use untangle_engine::{gia, io, mesh, resolve, response, scenes};
