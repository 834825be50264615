//! The settings of [`super::resolve`]: its own iteration, relaxation and polishing parameters,
//! and the response's gains in a table of their own.
//!
//! # TOML shape (`untangle resolve --settings FILE.toml`)
//! The resolve's own keys sit at the top level; the response's gains (the fields of
//! [`ResponseSettings`]) go in a `[response]` table, the same table the daemon's settings file
//! has. Every key is optional (missing ones keep their defaults); an unknown key, at the top
//! level or in `[response]`, is an error that names it, and a response key put at the top level
//! is an error that says to move it into `[response]`:
//!
//! ```toml
//! relax_iterations = 30
//! polish_rounds = 4
//!
//! [response]
//! stiffness = 50.0
//! ```
//!
//! Distances are in mean edge lengths of the input mesh unless a field says otherwise.

use crate::response::{ResponseSettings, SettingsError};
use serde::{Deserialize, Serialize};

/// Everything `resolve` can be tuned with (see the module docs for the TOML shape):
///
/// ```
/// use untangle_engine::resolve::ResolveSettings;
/// let s = ResolveSettings::from_toml_str("polish_rounds = 3\n[response]\nstiffness = 50.0").unwrap();
/// assert_eq!((s.polish_rounds, s.response.stiffness), (3, 50.0));
/// assert_eq!(s.relax_iterations, ResolveSettings::default().relax_iterations);
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ResolveSettings {
    /// Edge-length relaxation passes per iteration.
    pub relax_iterations: u32,
    /// How freely vertices without flags (far from any intersection) move during relaxation,
    /// relative to flagged ones (0 = pinned, 1 = as free).
    pub far_mobility: f64,
    /// How freely the vertices the correction just moved take part in the relaxation (0 = they
    /// stay where the correction put them; 1 = as free as the band). The input's edge lengths
    /// describe the tangled shape, so relaxing the corrected vertices fully would pull them back.
    pub moved_mobility: f64,
    /// After this many iterations without fewer intersecting pairs, the corrected vertices are
    /// pinned during relaxation (`moved_mobility` 0).
    pub stall_iterations: usize,
    /// Once intersection-free, at most this many more relaxation rounds, each kept where it
    /// leaves the mesh intersection-free (the vertices of triangles it would make intersect stay
    /// put) and only if the edge-length error drops (halving the step after a rejected one).
    pub polish_rounds: u32,
    /// The relaxation moves vertices within this many edge rings of a corrected or flagged
    /// vertex freely; beyond, `far_mobility` applies.
    pub relax_rings: u32,
    /// The mobile band is at least this many rings per mean edge length of the deepest
    /// penetration (target distance), so deep intersections on fine meshes spread their
    /// correction far enough; the relaxation then makes at least two passes per ring.
    pub depth_rings: f64,
    /// A vertex the correction moves at all moves at least this many mean edge lengths (of the
    /// input), so that shallow intersections, whose targets are very close, are pushed through
    /// instead of creeping toward the other side forever.
    pub min_step: f64,
    /// No force-driven move (force mode, and the boundary push in both modes) exceeds this many
    /// mean edge lengths in one iteration, so the relaxation can keep up (`max_force /
    /// stiffness` caps it in world units; this caps it relative to the mesh's resolution).
    /// Direct-separation displacements are not capped.
    pub max_step: f64,
    /// Force mode: a vertex moves `force_step * F / stiffness` world units per iteration (so an
    /// unsaturated force moves it that fraction of the way to its target).
    pub force_step: f64,
    /// Once intersection-free, vertices the resolve touched that sit exactly on another vertex
    /// (a contact the exact analysis, with its symbolic perturbation, counts as touching, not
    /// crossing) are moved this many mean edge lengths along their surface normal, to the side
    /// the analysis accepts, so that no exact contact is left for a tolerance-based checker
    /// (MeshLab) to count as an intersection.
    pub contact_step: f64,
    /// Once intersection-free, every vertex coordinate that moved less than this many mean edge
    /// lengths goes back exactly to its input value (kept only if the exact analysis still finds
    /// the mesh clean). The relaxation spreads vanishing moves (down to 1e-140) far into flat
    /// cloth; they change nothing a user sees, but make exactly coplanar neighbours almost
    /// coplanar, which a tolerance-based checker (MeshLab) reports as self-intersections.
    pub snap_back: f64,
    /// A loose piece (a connected component whose every path is a BI partnered on another
    /// piece: two pieces slotted into each other, nothing else holding them) takes this share of
    /// each correction as a move of the whole piece (the mean of the correction on it), the
    /// rest as the usual local move; in [0, 1]. 0 bends the cloth at the slot only, which
    /// stretches it in proportion to the slot's depth; 1 (the default) moves the pieces apart
    /// as wholes, without deforming them, by about half the slot's depth each.
    pub loose_piece_share: f64,
    /// A tangle whose first analysis finds at least this many paths (a garment fallen flat
    /// through itself) is resolved by the layer flip (docs/resolve.md, "Hard tangles"): inside
    /// vertices through the other layer and intersecting triangles' corners to their side of
    /// each other's planes, along normals, by the local gap; 0 never flips.
    pub flip_paths: usize,
    /// Layer flip: the gap a flipped vertex is put beyond the other layer, in its own mean edge
    /// lengths (of the input).
    pub flip_gap: f64,
    /// Layer flip: the share of the way through the other layer (plus the gap) an inside vertex
    /// moves in one iteration; the other layer's inside vertices move toward it as well.
    pub flip_share: f64,
    /// Layer flip: the share of the way beyond the other triangle's plane (plus the gap) a
    /// corner of an intersecting triangle moves in one iteration.
    pub flip_pair_share: f64,
    /// Layer flip: after this many flips in a row without fewer intersecting pairs than the
    /// best mesh seen, the resolve goes back to that mesh and goes on with the response's
    /// corrections (which finish what the flip leaves, at a larger edge change); 0 never does.
    pub flip_stall: usize,
    /// Once the flip has stalled, the response's corrections go on with this `min_step`, sized
    /// for layers a small part of an edge apart.
    pub flip_fine_min_step: f64,
    /// Once the flip has stalled, the response's corrections go on with this `[response]`
    /// `overshoot` (mean edge lengths).
    pub flip_fine_overshoot: f64,
    /// Layer flip: Jacobi edge-length passes after each flip.
    pub flip_relax_passes: u32,
    /// Layer flip: the relaxation mobility of the vertices the flip moved (the rest have 1).
    pub flip_moved_mobility: f64,
    /// The response's gains (the `[response]` table).
    pub response: ResponseSettings,
}

impl Default for ResolveSettings {
    fn default() -> Self {
        ResolveSettings {
            relax_iterations: 20,
            far_mobility: 0.05,
            moved_mobility: 0.03,
            stall_iterations: 8,
            polish_rounds: 12,
            relax_rings: 8,
            depth_rings: 2.0,
            min_step: 0.1,
            max_step: 0.5,
            force_step: 0.6,
            contact_step: 0.05,
            snap_back: 1e-6,
            loose_piece_share: 1.0,
            flip_paths: 64,
            flip_gap: 0.1,
            flip_share: 0.6,
            flip_pair_share: 0.5,
            flip_stall: 20,
            flip_fine_min_step: 0.02,
            flip_fine_overshoot: 0.03,
            flip_relax_passes: 3,
            flip_moved_mobility: 0.2,
            response: ResponseSettings::default(),
        }
    }
}

/// Why resolve settings could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum ResolveSettingsError {
    /// The TOML text does not parse or names an unknown key.
    #[error("bad resolve settings: {0} (see `ResolveSettings` for the keys and their units; the response's go in a `[response]` table)")]
    Toml(#[from] toml::de::Error),
    /// A response key at the top level.
    #[error(
        "bad resolve settings: `{key}` is a response setting; put it in the `[response]` table"
    )]
    Misplaced { key: String },
    /// A field of the resolve's own is out of its range.
    #[error("bad resolve settings: `{field}` {why}")]
    Range {
        field: &'static str,
        why: &'static str,
    },
    /// The `[response]` table is out of range, or the file could not be read.
    #[error(transparent)]
    Response(#[from] SettingsError),
}

impl ResolveSettings {
    /// Parses settings from TOML text (missing keys take their defaults) and checks them.
    pub fn from_toml_str(text: &str) -> Result<Self, ResolveSettingsError> {
        let table: toml::Table = toml::from_str(text)?;
        if let Some(key) = table
            .keys()
            .find(|k| *k != "response" && is_response_key(k) && !is_resolve_key(k))
        {
            return Err(ResolveSettingsError::Misplaced { key: key.clone() });
        }
        let s: ResolveSettings = toml::from_str(text)?;
        s.check()?;
        Ok(s)
    }

    /// Reads settings from a TOML file.
    pub fn load(path: &std::path::Path) -> Result<Self, ResolveSettingsError> {
        let text = std::fs::read_to_string(path).map_err(|source| SettingsError::Io {
            path: path.display().to_string(),
            source,
        })?;
        Self::from_toml_str(&text)
    }

    /// Checks every field's range, the `[response]` table's included.
    pub fn check(&self) -> Result<(), ResolveSettingsError> {
        for (field, x) in [
            ("far_mobility", self.far_mobility),
            ("moved_mobility", self.moved_mobility),
            ("min_step", self.min_step),
            ("depth_rings", self.depth_rings),
            ("max_step", self.max_step),
            ("force_step", self.force_step),
            ("contact_step", self.contact_step),
            ("snap_back", self.snap_back),
            ("flip_gap", self.flip_gap),
            ("flip_share", self.flip_share),
            ("flip_pair_share", self.flip_pair_share),
            ("flip_fine_min_step", self.flip_fine_min_step),
            ("flip_fine_overshoot", self.flip_fine_overshoot),
        ] {
            if !(x.is_finite() && x >= 0.0) {
                return Err(ResolveSettingsError::Range {
                    field,
                    why: "must be a finite number >= 0",
                });
            }
        }
        for (field, x) in [
            ("loose_piece_share", self.loose_piece_share),
            ("flip_moved_mobility", self.flip_moved_mobility),
        ] {
            if !(0.0..=1.0).contains(&x) {
                return Err(ResolveSettingsError::Range {
                    field,
                    why: "must be a number in [0, 1]",
                });
            }
        }
        self.response.check()?;
        Ok(())
    }
}

/// Whether `key` is a field of [`ResponseSettings`].
fn is_response_key(key: &str) -> bool {
    toml::Table::try_from(ResponseSettings::default()).is_ok_and(|t| t.contains_key(key))
}

/// Whether `key` is a field of [`ResolveSettings`].
fn is_resolve_key(key: &str) -> bool {
    toml::Table::try_from(ResolveSettings::default()).is_ok_and(|t| t.contains_key(key))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_round_trip_through_toml() {
        let d = ResolveSettings::default();
        let text = toml::to_string(&d).unwrap();
        assert!(text.contains("[response]"), "{text}");
        assert_eq!(ResolveSettings::from_toml_str(&text).unwrap(), d);
    }

    #[test]
    fn unknown_misplaced_and_out_of_range_keys_are_named() {
        let e = ResolveSettings::from_toml_str("polish_round = 3").unwrap_err();
        assert!(e.to_string().contains("polish_round"), "{e}");
        let e = ResolveSettings::from_toml_str("[response]\nstifness = 3.0").unwrap_err();
        assert!(e.to_string().contains("stifness"), "{e}");
        let e = ResolveSettings::from_toml_str("[response]\nrelax_iterations = 3").unwrap_err();
        assert!(e.to_string().contains("relax_iterations"), "{e}");
        let e = ResolveSettings::from_toml_str("stiffness = 3.0").unwrap_err();
        assert!(
            matches!(&e, ResolveSettingsError::Misplaced { key } if key == "stiffness"),
            "{e}"
        );
        assert!(e.to_string().contains("[response]"), "{e}");
        let e = ResolveSettings::from_toml_str("max_step = -1.0").unwrap_err();
        assert!(e.to_string().contains("max_step"), "{e}");
        let e = ResolveSettings::from_toml_str("[response]\nmax_force = -1.0").unwrap_err();
        assert!(e.to_string().contains("max_force"), "{e}");
    }
}
