//! Built-in scenes: tangled cloth meshes of every path kind, the benchmark sheets and the default
//! demo scene. Each scene is a function of its size, deterministic.
//!
//! Every scene is a set of grid-like sheets with a 2D parameterization (the grid's `(i, j) / n`,
//! counter-clockwise triangles in that
//! parameterization, no zero-area triangle and no non-manifold edge. Where a scene is meant to be
//! generic (no degenerate contact), its layers are offset by non-dyadic amounts so that no
//! intersection point lies on two mesh edges; where a scene is meant to be degenerate
//! (`flat_floor`, `two_layers_same_grid`) the degeneracy is exact (integer or dyadic coordinates).
//!
//! The kinds each scene produces are given in terms of the path kinds of Wicke, Lanker and Gross,
//! "Untangling Cloth With Boundaries":
//!
//! | scene | world chains | paths |
//! |---|---|---|
//! | `folded_flap_through` | one closed curve | a CLOSED pair |
//! | `flap_edge_dip` | one curve from the flap's free edge back to it | a BB/II pair |
//! | `slotted_cards` | one curve, boundary of card 2 to boundary of card 1 | a BI/BI pair |
//! | `fold_through_itself` | between two crease (loop) vertices | one LL |
//! | `crease_eight` | closed, through one crease (loop) vertex | EIGHT, split into a CLOSED pair |
//! | `crease_cross` | two curves from one crease vertex to the free edge | CROSS, split into BB/II |
//! | `crease_bli` | one curve from a crease (loop) vertex to the free edge | one BLI |
//! | `cone` | one ray from the apex (loop vertex) of a cone wound 400 degrees to its rim | one BLI |
//! | `tangled_sheet` | 3 closed curves, 2 free-edge dips | 3 CLOSED pairs, 2 BB/II pairs |
//! | `flat_floor` | none | none |
//! | `two_layers_same_grid` | degenerate: edges on edges | consistent paths, whatever they are |
//! | `default` | as `folded_flap_through` (size 32) | a CLOSED pair |
//!
//! [`build_detailed`] also returns a [`Role`] per vertex, so that tests can compute the expected
//! inside regions from the construction (with exact predicates) rather than from the analysis.

mod cards;
mod cone;
mod crease;
mod crease_bli;
mod crease_cross;
mod crease_eight;
mod degenerate;
mod flap_edge_dip;
mod fold_through_itself;
mod folded_flap_through;
mod sheet;
mod tangled_sheet;
mod u_fold;

use crate::mesh::Mesh;

/// Why a scene could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SceneError {
    #[error("unknown scene `{0}` (try `untangle scene --list`)")]
    Unknown(String),
    #[error("scene `{name}` needs a size of at least {min}, got {size}")]
    TooSmall {
        name: &'static str,
        min: usize,
        size: usize,
    },
    #[error("scene `{name}` accepts a size of at most {max}, got {size}")]
    TooLarge {
        name: &'static str,
        max: usize,
        size: usize,
    },
}

/// What part of a scene's construction a vertex belongs to.
///
/// Folded scenes (`folded_flap_through`, `flap_edge_dip`, `tangled_sheet`, `default`,
/// `fold_through_itself`, `crease_eight`, `crease_cross`, `crease_bli`) consist of a flat lower sheet at
/// `z == 0` exactly, a fold (the U-fold's rows, or the crease's vertices, also at `z == 0` for a
/// crease), and an upper sheet lying over the lower one; the upper sheet is a graph over the
/// lower sheet's plane where it passes through it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Role {
    /// The flat base (lower sheet), all `z == 0.0` exactly.
    Lower,
    /// The fold between the sheets (for a sharp crease: the crease vertices, at `z == 0.0`).
    Fold,
    /// The flap (upper sheet), above the base except where it is pushed through.
    Upper,
    /// Any other scene's vertex (cards, flat scenes).
    Other,
}

/// A scene's mesh with the role of each vertex.
#[derive(Clone, Debug, Default)]
pub struct Scene {
    pub mesh: Mesh,
    /// One per vertex.
    pub roles: Vec<Role>,
}

/// Names of the built-in scenes.
pub const NAMES: &[&str] = &[
    "default",
    "folded_flap_through",
    "flap_edge_dip",
    "slotted_cards",
    "fold_through_itself",
    "crease_eight",
    "crease_cross",
    "crease_bli",
    "cone",
    "tangled_sheet",
    "flat_floor",
    "two_layers_same_grid",
];

/// The largest size any scene accepts (a 2000x2000 grid is 8 million triangles).
pub const MAX_SIZE: usize = 2000;

/// Builds scene `name`; `size` is its resolution (grid vertices along a side), `None` the default.
pub fn build(name: &str, size: Option<usize>) -> Result<Mesh, SceneError> {
    build_detailed(name, size).map(|s| s.mesh)
}

/// The default size of scene `name`, and its minimum size.
pub fn sizes(name: &str) -> Result<(usize, usize), SceneError> {
    Ok(match name {
        "default" => (32, 16),
        "folded_flap_through" => (24, 16),
        "flap_edge_dip" => (24, 16),
        "tangled_sheet" => (36, 36),
        "slotted_cards" => (13, 4),
        "fold_through_itself" => (14, 10),
        "crease_eight" => (12, 8),
        "crease_cross" => (12, 8),
        "crease_bli" => (12, 10),
        "cone" => (10, 4),
        "flat_floor" => (16, 2),
        "two_layers_same_grid" => (9, 5),
        _ => return Err(SceneError::Unknown(name.to_string())),
    })
}

/// Builds scene `name` with the role of every vertex.
pub fn build_detailed(name: &str, size: Option<usize>) -> Result<Scene, SceneError> {
    let (default, min) = sizes(name)?;
    let size = size.unwrap_or(default);
    let static_name = NAMES
        .iter()
        .copied()
        .find(|n| *n == name)
        .unwrap_or("scene");
    if size < min {
        return Err(SceneError::TooSmall {
            name: static_name,
            min,
            size,
        });
    }
    if size > MAX_SIZE {
        return Err(SceneError::TooLarge {
            name: static_name,
            max: MAX_SIZE,
            size,
        });
    }
    Ok(match name {
        "default" | "folded_flap_through" => folded_flap_through::build(size),
        "flap_edge_dip" => flap_edge_dip::build(size),
        "tangled_sheet" => tangled_sheet::build(size),
        "slotted_cards" => cards::build(size),
        "fold_through_itself" => fold_through_itself::build(size),
        "crease_eight" => crease_eight::build(size),
        "crease_cross" => crease_cross::build(size),
        "crease_bli" => crease_bli::build(size),
        "cone" => cone::build(size),
        "flat_floor" => degenerate::flat_floor(size),
        "two_layers_same_grid" => degenerate::two_layers_same_grid(size),
        _ => return Err(SceneError::Unknown(name.to_string())),
    })
}

mod motion;
pub use cards::{slotted_cards, SLOT_ACROSS, SLOT_DEPTH};
pub use motion::drift;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::{validate, Topology};

    #[test]
    fn every_scene_is_a_valid_mesh_at_its_sizes() {
        for name in NAMES {
            let (default, min) = sizes(name).unwrap();
            for size in [min, default, default + 3] {
                let s = build_detailed(name, Some(size)).unwrap();
                validate(&s.mesh).unwrap_or_else(|e| panic!("{name} {size}: {e}"));
                Topology::build(&s.mesh).unwrap_or_else(|e| panic!("{name} {size}: {e}"));
                assert_eq!(s.roles.len(), s.mesh.vertex_count(), "{name}");
                // Counter-clockwise in the parameterization.
                for t in 0..s.mesh.triangle_count() {
                    let [a, b, c] = s.mesh.triangle_uvs(t);
                    let area = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
                    assert!(area > 0.0, "{name} {size}: triangle {t} is not CCW in uv");
                }
            }
        }
    }

    #[test]
    fn scenes_are_deterministic() {
        for name in NAMES {
            assert_eq!(build(name, None).unwrap(), build(name, None).unwrap());
        }
    }

    #[test]
    fn sizes_are_checked() {
        assert!(matches!(
            build("crease_bli", Some(1)),
            Err(SceneError::TooSmall { .. })
        ));
        assert!(matches!(
            build("flat_floor", Some(MAX_SIZE + 1)),
            Err(SceneError::TooLarge { .. })
        ));
        assert!(matches!(build("nope", None), Err(SceneError::Unknown(_))));
    }

    #[test]
    fn tangled_sheet_has_the_benchmark_sizes() {
        for (n, tris) in [(36, 2450), (126, 31250), (224, 99458)] {
            assert_eq!(
                build("tangled_sheet", Some(n)).unwrap().triangle_count(),
                tris
            );
        }
    }
}
