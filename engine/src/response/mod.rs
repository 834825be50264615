//! The collision response (the paper's section 5): given the analysis of a tangled mesh,
//! per-vertex correction forces, direct-separation displacements and the CCD-disable mask.
//!
//! One file an operation, in the order [`Responder::run`] calls them:
//! - `rbf`: the thin-plate RBF correspondence between a path and its partner ([`RbfFit`]).
//! - `targets`: each inside vertex's target, located on the partner side with a uv BVH
//!   ([`UvLocator`], [`Target`]).
//! - `forces`: eq. 4 penalty forces ([`penalty_force`]), applied symmetrically (momentum is
//!   conserved), and the sample points of vertex-free regions.
//! - `boundary_push`: the BI/BI distance-to-boundary push, eqs. 5-6 ([`BoundaryField`],
//!   [`boundary_force`]).
//! - `masks`: the CCD-disable mask (below).
//! - `displace`: the direct-separation displacements ([`Response::displacements`]).
//! - `respond`: the whole response with reusable buffers ([`Responder`], [`respond()`]).
//! - `physics`: what a simulator declares of itself (masses, time step, thickness: [`Physics`]).
//! - `correct`: corrections in physical units, bounded and momentum-conserving by construction.
//! - `track`: the closed loop: paths followed across frames, per-path gains, cleared paths held
//!   apart ([`PathTrack`]).
//! - `keep_apart`: for a simulator without cloth-cloth collision ([`SelfContact::Daemon`]),
//!   vertices about to come closer than the gap to a triangle are kept on their side.
//! - `vertex_map`: per-vertex scratch for the few vertices a step touches (dense, cleared at
//!   the cost of what was set).
//!
//! Gains live in [`ResponseSettings`].
//!
//! # The CCD-disable mask
//! [`Response::flags`] holds one `u32` per vertex. A simulator running collision prevention
//! (continuous collision detection) next to the untangling switches CCD off for every vertex
//! whose flags are nonzero, so wrong-side cloth can cross back through the cloth it is tangled
//! with.
//!
//! | bit | name | set on |
//! |---|---|---|
//! | `1` | [`INSIDE`] | every inside vertex of any path (the wrong-side cloth) |
//! | `2` | [`NEAR_PATH`] | the band around the intersection lines: the vertices of every intersecting triangle, grown by [`ResponseSettings::band_rings`] edge rings and by [`ResponseSettings::band_width`] world units along edges |
//! | `4` | [`BOUNDARY_PUSH`] | every vertex receiving a BI/BI boundary-push force (both sides) |
//! | `8` | [`SETTLING`] | vertices of a path that cleared in the last frames, held apart (physical units only) |
//!
//! Other bits are reserved and always zero.

pub(crate) mod boundary_push;
pub(crate) mod correct;
pub(crate) mod displace;
pub(crate) mod forces;
pub(crate) mod geom;
pub(crate) mod keep_apart;
pub(crate) mod masks;
pub(crate) mod physics;
pub(crate) mod rbf;
pub(crate) mod respond;
pub(crate) mod sampling;
pub(crate) mod settings;
pub(crate) mod targets;
pub(crate) mod track;
pub(crate) mod vertex_map;

/// Small hand-built meshes and analyses, for tests here and in the crates above (feature
/// `test-support`).
#[cfg(any(test, feature = "test-support"))]
pub mod test_meshes;

pub use boundary_push::{boundary_force, BoundaryField};
pub use correct::CouplingReport;
pub use forces::penalty_force;
pub use masks::{BOUNDARY_PUSH, INSIDE, NEAR_PATH, SETTLING};
pub use physics::{check_dt, Masses, Physics, PhysicsError, SelfContact};
pub use rbf::{RbfError, RbfFit};
pub(crate) use respond::Touched;
pub use respond::{
    respond, Correction, PathIssue, Responder, Response, ResponseError, ResponseTimings,
};
pub use settings::{ResponseSettings, SettingsError};
pub use targets::{Location, Target, UvLocator};
pub use track::PathTrack;
