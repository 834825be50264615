//! The collision response (the paper's section 5): given the analysis of a tangled mesh,
//! per-vertex correction forces, direct-separation displacements and the CCD-disable mask.
//!
//! One file an operation, in the order [`Responder::run`] calls them:
//! - [`rbf`]: the thin-plate RBF correspondence between a path and its partner.
//! - [`targets`]: each inside vertex's target, located on the partner side with a uv BVH.
//! - [`forces`]: eq. 4 penalty forces, applied symmetrically (momentum is conserved), and the
//!   sample points of vertex-free regions.
//! - [`boundary_push`]: the BI/BI distance-to-boundary push (eqs. 5-6).
//! - [`masks`]: the CCD-disable flags ([`INSIDE`], [`NEAR_PATH`], [`BOUNDARY_PUSH`]).
//! - [`displace`]: the direct-separation displacements.
//! - [`respond`]: the whole response with reusable buffers.
//!
//! Gains live in [`ResponseSettings`].

pub mod boundary_push;
pub mod displace;
pub mod forces;
pub(crate) mod geom;
pub mod masks;
pub mod rbf;
pub mod respond;
pub(crate) mod sampling;
pub mod settings;
pub mod targets;

#[cfg(test)]
pub(crate) mod test_meshes;

pub use boundary_push::{boundary_force, BoundaryField};
pub use forces::penalty_force;
pub use masks::{BOUNDARY_PUSH, INSIDE, NEAR_PATH};
pub use rbf::{RbfError, RbfFit};
pub(crate) use respond::Touched;
pub use respond::{respond, PathIssue, Responder, Response, ResponseError, ResponseTimings};
pub use settings::{ResponseSettings, SettingsError};
pub use targets::{Location, Target, UvLocator};
