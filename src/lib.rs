//! `untangle`: history-free global intersection analysis (GIA) for cloth, after Wicke, Lanker and
//! Gross, "Untangling Cloth With Boundaries" (VMV 2006).
//!
//! # Layout
//! A frame's data flows one way through these modules:
//!
//! - [`mesh`]: the cloth mesh (positions, per-corner uvs, triangles), its validation and its
//!   topology (edges, boundary, vertex fans, components).
//! - [`gia`]: the analysis, one file a stage: `predicates` (exact orientation with symbolic
//!   perturbation) -> `broad_phase` (parry's BVH over triangle boxes) -> `tri_tri` (exact
//!   triangle/triangle segments with labelled end points) -> `chains` (path assembly by hash
//!   lookup) -> `classify` (kinds, splitting, partners) -> `regions` (inside regions by flood fill).
//! - [`io`]: OBJ/PLY reading and writing and the JSON report.
//! - [`scenes`]: built-in tangled meshes of every path kind, for tests, benchmarks and the demo.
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
