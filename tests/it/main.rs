//! The integration tests of the `untangle` crate, in one test binary (one build and one link of
//! the workspace for all of them; nextest still runs every test in a process of its own).
//! One module a subject; `common` holds the shared fixtures and IPC peers, `tangles` the
//! random tangled meshes.

mod common;
mod tangles;

mod analysis_response_no_panic;
mod cli_analyze;
mod cli_resolve_render;
mod garments;
mod gia_basic;
mod gia_frame_load;
mod gia_reference;
mod hostile_ipc_extra;
mod io_obj;
mod io_ply;
mod mock_convergence;
mod regions_parity;
mod resolve_bibi;
mod resolve_scenes;
mod resolve_thickness;
mod scenes_kinds;
mod serve_e2e;
mod serve_incremental;
mod serve_many;
mod serve_physical;
mod serve_session_owner;
