//! Gains and tolerances of the collision response, in one struct with a [`Default`], loadable
//! from TOML.
//!
//! # Units
//! - *world units*: whatever the mesh positions are in (metres for most simulators).
//! - *uv units*: the parameter domain's units (the `vt` coordinates of an OBJ).
//! - *response units* (a simulator that declared no masses or time step): a force is `stiffness`
//!   times a world distance, capped at `max_force`; the simulator scales it by its own time step
//!   and inverse mass.
//! - *physical units* (masses and a time step declared, [`super::Physics`]): the correction is
//!   a move of each vertex for one step, at most `step_bound` local edge lengths, given as a
//!   force, a velocity change and a position change; `stiffness` and `max_force` do not enter.

use serde::{Deserialize, Serialize};

/// Everything the response can be tuned with. Every field has a default (see [`Default`]), so a
/// TOML file may set only the fields it changes (an unknown field is an error naming it; the
/// offline resolve's own parameters are in `crate::resolve::ResolveSettings`, not here):
///
/// ```
/// let s = untangle_engine::response::ResponseSettings::from_toml_str("stiffness = 50.0").unwrap();
/// assert_eq!(s.stiffness, 50.0);
/// assert_eq!(s.max_force, untangle_engine::response::ResponseSettings::default().max_force);
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ResponseSettings {
    /// `k` of the paper's eq. 4: force per world unit of distance between an inside point and its
    /// target (force units / world unit).
    pub stiffness: f64,
    /// `F_max` of eq. 4: the largest force magnitude on one point (force units).
    pub max_force: f64,
    /// Eq. 4 aims past contact: each inside point's force pulls it toward its target moved this
    /// many mean edge lengths (of the target triangle, in world units) beyond the partner
    /// surface, along that triangle's normal on the far side from the point. With `0` (the
    /// paper's eq. 4) the forces vanish where the two sheets meet, so a simulator whose cloth
    /// does not carry momentum through stops at contact with the tangle left. The reaction at
    /// the target is still `-F` (forces sum to zero). Direct-separation displacements are not
    /// affected. Default 0.15: the bundled mock's demo (drape 24) and every cell
    /// `tests/it/mock_convergence.rs` asserts hold, and the MuJoCo drape example still reaches 0;
    /// from 0.25 on, that example has tangled steps among its last 100 (its vertices weigh
    /// 0.75 g, and the push throws them through other layers).
    pub overshoot: f64,
    /// `k` of the boundary push (eq. 6): force per uv unit of distance to the cloth boundary
    /// (force units / uv unit).
    pub boundary_stiffness: f64,
    /// `F_max` of the boundary push (force units).
    pub boundary_max_force: f64,
    /// The CCD band: vertices within this many edge rings of an intersecting triangle's vertices
    /// get [`crate::response::NEAR_PATH`].
    pub band_rings: u32,
    /// The CCD band, metric part: vertices within this world distance (measured along mesh edges)
    /// of an intersecting triangle's vertices also get `NEAR_PATH`. `0` switches it off.
    pub band_width: f64,
    /// Fewest RBF centers on a path (never below 3, whatever is set here).
    pub min_centers: usize,
    /// Most RBF centers on a path.
    pub max_centers: usize,
    /// Arc-length spacing of RBF centers, in multiples of the path's mean segment length (so the
    /// count grows with the path's length measured in the mesh's resolution):
    /// `count = clamp(ceil(segments / center_spacing), min_centers, max_centers)`.
    pub center_spacing: f64,
    /// Size of the jitter added to collinear RBF centers, as a fraction of the path's arc length
    /// in uv (dimensionless).
    pub jitter: f64,
    /// Centers count as collinear when the smaller principal axis of their spread is below this
    /// fraction of the larger one (dimensionless; a conditioning threshold of the linear system,
    /// not a geometric decision).
    pub collinear_ratio: f64,
    /// How many times to jitter (each time twice as strongly) before giving up on a path.
    pub jitter_attempts: u32,
    /// Direct displacement: inside vertices move this fraction of the way to their targets
    /// ("a bit more than half-way").
    pub displacement_fraction: f64,
    /// Seed of the deterministic sampling (sample points in inside regions without vertices,
    /// jitter).
    pub seed: u64,
    /// Attempts to draw a sample point inside the path in one triangle of a vertex-free region.
    pub sample_tries: u32,
    /// Physical units: no correction moves a vertex more than this many of its local edge
    /// lengths (the mean length of its edges) in one step, whatever the masses and the time step
    /// (a move of more than an edge length a step can carry a vertex through the other layer).
    pub step_bound: f64,
    /// Physical units: nor faster than this many of its local edge lengths per second of
    /// simulated time. A correction given as a velocity stays in the simulator's cloth after the
    /// step, and the cloth's own dynamics (gravity, stretching, contact) are paced in seconds,
    /// not steps: at a small time step `step_bound` alone would ask for speeds the cloth cannot
    /// follow. The bound of a step is `min(step_bound, max_speed * dt)` edge lengths.
    pub max_speed: f64,
    /// Physical units: the share of its remaining distance a new path asks its points to move
    /// in one step (within the step bound).
    pub gain: f64,
    /// Physical units: a path not smaller than when last seen has its gain multiplied by this.
    pub gain_rise: f64,
    /// Physical units: a path smaller than when last seen has its gain multiplied by this.
    pub gain_fall: f64,
    /// Physical units: the gains stay within `gain_min..=gain_max`.
    pub gain_min: f64,
    /// Physical units: see `gain_min`.
    pub gain_max: f64,
    /// Physical units: frames a cleared path's vertices are held apart at most.
    pub settle_frames: u32,
    /// Physical units: the separation (in local edge lengths) a cleared path's vertices are held
    /// apart to when the simulator declared no thickness; with `SelfContact::Daemon`, the gap
    /// (in mean edge lengths) every layer is kept at.
    pub settle_gap: f64,
    /// Physical units: each pull's moves are spread over this many edge rings around the
    /// vertices it moves (momentum handed on in equal shares to a vertex and its free
    /// neighbours, once a ring), then scaled back to the pull's largest move. A pull on one
    /// vertex alone asks the cloth to stretch around it, which a simulator's stiff or
    /// inextensible edges undo; spread, the same pull moves a patch. `0`: each pull moves only
    /// its own corners.
    pub spread_rings: u32,
}

impl Default for ResponseSettings {
    fn default() -> Self {
        ResponseSettings {
            stiffness: 100.0,
            max_force: 10.0,
            overshoot: 0.15,
            boundary_stiffness: 100.0,
            boundary_max_force: 10.0,
            band_rings: 1,
            band_width: 0.0,
            min_centers: 5,
            max_centers: 30,
            center_spacing: 2.0,
            jitter: 1e-3,
            collinear_ratio: 1e-6,
            jitter_attempts: 6,
            displacement_fraction: 0.6,
            seed: 0x5eed_c10f,
            sample_tries: 32,
            step_bound: 0.25,
            max_speed: 50.0,
            gain: 0.5,
            gain_rise: 1.25,
            gain_fall: 0.9,
            gain_min: 0.1,
            gain_max: 1.0,
            settle_frames: 30,
            settle_gap: 0.1,
            spread_rings: 3,
        }
    }
}

/// The largest [`ResponseSettings::spread_rings`] (the cost of a pull grows with its square).
pub const MAX_SPREAD_RINGS: u32 = 8;

/// Why settings could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum SettingsError {
    /// The TOML text does not parse or names an unknown field.
    #[error("bad response settings: {0} (see `ResponseSettings` for the fields and their units)")]
    Toml(#[from] toml::de::Error),
    /// A field is out of its range.
    #[error("bad response settings: `{field}` {why}")]
    Range {
        field: &'static str,
        why: &'static str,
    },
    /// The file could not be read.
    #[error("cannot read settings file {path}: {source}")]
    Io {
        path: String,
        source: std::io::Error,
    },
}

impl ResponseSettings {
    /// Parses settings from TOML text (missing fields take their defaults) and checks them.
    pub fn from_toml_str(text: &str) -> Result<Self, SettingsError> {
        let s: ResponseSettings = toml::from_str(text)?;
        s.check()?;
        Ok(s)
    }

    /// Reads settings from a TOML file.
    pub fn load(path: &std::path::Path) -> Result<Self, SettingsError> {
        let text = std::fs::read_to_string(path).map_err(|source| SettingsError::Io {
            path: path.display().to_string(),
            source,
        })?;
        Self::from_toml_str(&text)
    }

    /// Checks every field's range.
    pub fn check(&self) -> Result<(), SettingsError> {
        let nonneg = |field, x: f64| {
            if x.is_finite() && x >= 0.0 {
                Ok(())
            } else {
                Err(SettingsError::Range {
                    field,
                    why: "must be a finite number >= 0",
                })
            }
        };
        nonneg("stiffness", self.stiffness)?;
        nonneg("max_force", self.max_force)?;
        nonneg("overshoot", self.overshoot)?;
        nonneg("boundary_stiffness", self.boundary_stiffness)?;
        nonneg("boundary_max_force", self.boundary_max_force)?;
        nonneg("band_width", self.band_width)?;
        nonneg("jitter", self.jitter)?;
        nonneg("collinear_ratio", self.collinear_ratio)?;
        nonneg("displacement_fraction", self.displacement_fraction)?;
        nonneg("settle_gap", self.settle_gap)?;
        for (field, x) in [
            ("step_bound", self.step_bound),
            ("max_speed", self.max_speed),
            ("gain", self.gain),
            ("gain_rise", self.gain_rise),
            ("gain_fall", self.gain_fall),
            ("gain_min", self.gain_min),
            ("gain_max", self.gain_max),
        ] {
            if !(x.is_finite() && x > 0.0) {
                return Err(SettingsError::Range {
                    field,
                    why: "must be a finite number > 0",
                });
            }
        }
        if self.gain_min > self.gain_max {
            return Err(SettingsError::Range {
                field: "gain_max",
                why: "must be at least gain_min",
            });
        }
        if self.spread_rings > MAX_SPREAD_RINGS {
            return Err(SettingsError::Range {
                field: "spread_rings",
                why: "must be at most 8",
            });
        }
        if self.step_bound > 1.0 {
            return Err(SettingsError::Range {
                field: "step_bound",
                why: "must be at most 1 (a vertex moving more than an edge length a step tunnels)",
            });
        }
        if !(self.center_spacing.is_finite() && self.center_spacing > 0.0) {
            return Err(SettingsError::Range {
                field: "center_spacing",
                why: "must be a finite number > 0",
            });
        }
        if self.max_centers < self.min_centers.max(3) {
            return Err(SettingsError::Range {
                field: "max_centers",
                why: "must be at least min_centers and at least 3",
            });
        }
        if self.max_centers > 1000 {
            return Err(SettingsError::Range {
                field: "max_centers",
                why: "must be at most 1000 (the RBF system is dense)",
            });
        }
        Ok(())
    }

    /// The bound on one step's move in local edge lengths for a time step `dt` (physical units):
    /// `min(step_bound, max_speed * dt)`.
    pub fn step_limit(&self, dt: f64) -> f64 {
        self.step_bound.min(self.max_speed * dt)
    }

    /// The number of RBF centers for a path of `segments` segments.
    pub(crate) fn center_count(&self, segments: usize) -> usize {
        let lo = self.min_centers.max(3);
        let hi = self.max_centers.max(lo);
        let n = (segments as f64 / self.center_spacing).ceil();
        (n.clamp(lo as f64, hi as f64)) as usize
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_round_trip_through_toml() {
        let d = ResponseSettings::default();
        let text = toml::to_string(&d).unwrap();
        assert_eq!(ResponseSettings::from_toml_str(&text).unwrap(), d);
    }

    #[test]
    fn unknown_field_and_bad_range_are_named() {
        let e = ResponseSettings::from_toml_str("stifness = 3.0").unwrap_err();
        assert!(e.to_string().contains("stifness"), "{e}");
        let e = ResponseSettings::from_toml_str("max_force = -1.0").unwrap_err();
        assert!(e.to_string().contains("max_force"), "{e}");
        let e = ResponseSettings::from_toml_str("min_centers = 10\nmax_centers = 8").unwrap_err();
        assert!(e.to_string().contains("max_centers"), "{e}");
    }

    #[test]
    fn center_count_is_bounded_and_never_below_three() {
        let mut s = ResponseSettings::default();
        assert_eq!(s.center_count(1), 5);
        assert_eq!(s.center_count(20), 10);
        assert_eq!(s.center_count(10_000), 30);
        s.min_centers = 0;
        assert_eq!(s.center_count(0), 3);
    }
}
