//! `untangle-engine`: history-free global intersection analysis (GIA) for cloth and the
//! corrections that untangle it, after Wicke, Lanker and Gross, "Untangling Cloth With
//! Boundaries" (VMV 2006). No IPC: a simulator can embed it in its own process.
//!
//! # Layout
//! A frame's data flows one way through these modules (mesh -> analysis -> response), none
//! reaching back:
//!
//! - [`mesh`]: the cloth mesh (positions, per-corner uvs, triangles), its validation, its
//!   topology (edges, boundary, vertex fans, components) and its cut into manifold sheets.
//! - [`gia`]: the analysis, one file a stage: `predicates` (exact orientation with symbolic
//!   perturbation) -> `flat_fans` (fans that cannot self-intersect) -> `broad_phase` (parry's BVH
//!   over clusters of triangles) -> `tri_tri` (exact triangle/triangle segments with labelled end
//!   points) -> `chains` (path assembly by hash lookup) -> `classify` (kinds, splitting,
//!   partners) -> `regions` (inside regions by flood fill).
//! - [`response`]: RBF correspondence, targets, corrections in physical units, boundary push,
//!   CCD masks, path tracking, the layer keeper, displacements.
//! - [`resolve`]: offline untangling of a mesh by repeated analysis and response.
//! - [`io`]: OBJ/PLY reading and writing and the JSON report.
//! - [`vec3`]: the one small vector type of the engine's geometry.
//! - [`scenes`]: built-in tangled meshes of every path kind, for tests, benchmarks, demos and a
//!   simulator's own coupling tests.
pub mod gia;
pub mod io;
pub mod mesh;
pub mod resolve;
pub mod response;
pub mod scenes;
#[cfg(test)]
mod test_rng;
pub mod vec3;
