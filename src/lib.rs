//! `untangle`: history-free global intersection analysis (GIA) for cloth, after Wicke, Lanker and
//! Gross, "Untangling Cloth With Boundaries" (VMV 2006).
//!
//! # Layout
//! A frame's data flows one way through these modules (frame -> analysis -> response ->
//! publish), none reaching back:
//!
//! - [`mesh`]: the cloth mesh (positions, per-corner uvs, triangles), its validation and its
//!   topology (edges, boundary, vertex fans, components).
//! - [`gia`]: the analysis, one file a stage: `predicates` (exact orientation with symbolic
//!   perturbation) -> `flat_fans` (fans that cannot self-intersect) -> `broad_phase` (parry's BVH
//!   over clusters of triangles) -> `tri_tri` (exact triangle/triangle segments with labelled end
//!   points) -> `chains` (path assembly by hash lookup) -> `classify` (kinds, splitting,
//!   partners) -> `regions` (inside regions by flood fill).
//! - [`response`]: RBF correspondence, targets, forces, boundary push, CCD masks, displacements.
//! - [`serve`]: the daemon: iceoryx2 ports, frame validation, the per-mesh state, the frame loop.
//! - [`mock`]: the bundled mock publisher (a small cloth simulator coupled like an external one).
//! - [`resolve`], [`render`]: offline untangling and pictures.
//! - [`io`]: OBJ/PLY reading and writing and the JSON report.
//! - [`scenes`]: built-in tangled meshes of every path kind, for tests, benchmarks and the demo.
//! - [`cli`]: one file a subcommand; `src/main.rs` only parses and dispatches.
pub mod cli;
pub mod gia;
pub mod io;
pub mod mesh;
pub mod mock;
pub mod render;
pub mod resolve;
pub mod response;
pub mod scenes;
pub mod serve;
