//! Global intersection analysis (GIA): every intersection path of a cloth mesh, classified as in
//! the paper, with its partner and its inside region.
//!
//! One file a stage, in the order a frame flows through them:
//! - [`predicates`]: exact orientation tests with symbolic perturbation (simulation of simplicity).
//! - `flat_fans`: vertices whose fan provably cannot self-intersect (most of the cloth).
//! - `frame_load`: a frame's f32 positions widened, checked and compared with the last frame's.
//! - `broad_phase`: candidate triangle pairs from parry's BVH over clusters of triangles.
//! - `tri_tri`: exact triangle/triangle intersection segments with labelled end points.
//! - `chains`: path assembly: segments joined by their end point labels (one hash lookup each).
//! - `classify`: the parameter-domain paths of each chain, their kinds, splits and partners.
//! - `regions`: inside regions by parallel flood fill (and the BLI disc).
//! - `sheet_results`: results on a mesh cut open at its seams, said in the input's vertices.
//! - `analyze`: the [`Analyzer`] that runs them, incrementally between frames.

pub(crate) mod broad_phase;
pub use broad_phase::BoxMargins;
pub(crate) mod chains;
pub(crate) mod classify;
pub(crate) mod flat_fans;
pub(crate) mod frame_load;
pub mod predicates;
pub(crate) mod regions;
mod sheet_results;
pub(crate) mod tri_tri;

mod analyze;
mod types;

pub use analyze::{analyze, analyze_with_topology, intersect_triangles, Analyzer, LoadedFrame};
pub use types::*;
