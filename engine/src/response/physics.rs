//! What the simulator declares of itself (vertex masses, time step, collision thickness), so
//! that corrections come in physical units ([`crate::response::correct`]).

/// The vertex masses of a mesh, in the simulator's mass unit.
#[derive(Clone, Debug, Default, PartialEq)]
pub enum Masses {
    /// Not declared: the response answers in response units.
    #[default]
    Unknown,
    /// One mass for every vertex (> 0).
    Uniform(f64),
    /// One mass per vertex; `0` pins a vertex (no correction moves it).
    PerVertex(Vec<f64>),
}

/// The simulator's physics as the response needs it. `Physics::default()` declares nothing.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Physics {
    pub masses: Masses,
    /// The time step in seconds that follows the frame (0: unknown).
    pub dt: f64,
    /// Collision thickness in world units (0: unknown).
    pub thickness: f64,
    /// Who keeps the cloth's layers apart where no path is.
    pub self_contact: SelfContact,
}

/// Who keeps the layers of the cloth apart between tangles.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum SelfContact {
    /// The simulator has cloth-cloth collision of its own (the daemon only untangles).
    #[default]
    Simulator,
    /// The simulator has none: the daemon also pushes apart every vertex that is about to come
    /// closer than the thickness to a triangle of the cloth ([`crate::response::ResponseSettings::settle_gap`]
    /// mean edge lengths when no thickness is declared), so a cleared cloth stays clear.
    Daemon,
}

impl Physics {
    /// Whether corrections can be given in physical units: masses and a time step known.
    pub fn is_physical(&self) -> bool {
        !matches!(self.masses, Masses::Unknown) && self.dt > 0.0
    }

    /// The inverse mass of vertex `v` (0 for a pinned vertex; 1 when masses are unknown).
    #[inline]
    pub fn inv_mass(&self, v: usize) -> f64 {
        let m = match &self.masses {
            Masses::Unknown => return 1.0,
            Masses::Uniform(m) => *m,
            Masses::PerVertex(ms) => ms.get(v).copied().unwrap_or(0.0),
        };
        if m > 0.0 && m.is_finite() {
            1.0 / m
        } else {
            0.0
        }
    }

    /// The mass of vertex `v` (0 for a pinned vertex; 1 when masses are unknown).
    #[inline]
    pub fn mass(&self, v: usize) -> f64 {
        match &self.masses {
            Masses::Unknown => 1.0,
            Masses::Uniform(m) => *m,
            Masses::PerVertex(ms) => ms.get(v).copied().unwrap_or(0.0),
        }
    }

    /// Checks the values a client sent, for `vertices` vertices: masses finite, in `0..=MAX_MASS`,
    /// at least one `> 0`; `dt` 0 (not given) or in `MIN_DT..=MAX_DT` seconds; `thickness` finite
    /// and `>= 0`.
    pub fn check(&self, vertices: usize) -> Result<(), PhysicsError> {
        match &self.masses {
            Masses::Unknown => {}
            Masses::Uniform(m) => {
                if !(m.is_finite() && *m > 0.0 && *m <= MAX_MASS) {
                    return Err(PhysicsError::Mass {
                        vertex: None,
                        value: *m,
                    });
                }
            }
            Masses::PerVertex(ms) => {
                if ms.len() != vertices {
                    return Err(PhysicsError::MassCount {
                        masses: ms.len(),
                        vertices,
                    });
                }
                if let Some((v, &m)) = ms
                    .iter()
                    .enumerate()
                    .find(|(_, m)| !(m.is_finite() && (0.0..=MAX_MASS).contains(*m)))
                {
                    return Err(PhysicsError::Mass {
                        vertex: Some(v),
                        value: m,
                    });
                }
                if !ms.iter().any(|&m| m > 0.0) {
                    return Err(PhysicsError::AllPinned);
                }
            }
        }
        check_dt(self.dt)?;
        if !(self.thickness.is_finite() && self.thickness >= 0.0) {
            return Err(PhysicsError::Thickness(self.thickness));
        }
        Ok(())
    }
}

/// The largest vertex mass accepted (in the simulator's mass unit).
pub const MAX_MASS: f64 = 1e9;
/// The shortest time step accepted, in seconds (1e-6 as the f32 a client sends).
pub const MIN_DT: f64 = 1e-6f32 as f64;
/// The longest time step accepted, in seconds.
pub const MAX_DT: f64 = 1.0;

/// Checks a time step: 0 (not given) or finite in `MIN_DT..=MAX_DT` seconds.
pub fn check_dt(dt: f64) -> Result<(), PhysicsError> {
    if dt == 0.0 || (MIN_DT..=MAX_DT).contains(&dt) {
        Ok(())
    } else {
        Err(PhysicsError::Dt(dt))
    }
}

/// Why declared physics are refused.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum PhysicsError {
    #[error("{} mass {value} is not a number in {} (at most 1e9)", vertex.map_or("the uniform".to_string(), |v| format!("vertex {v}'s")), if vertex.is_some() { "0..=1e9 (0 = pinned)" } else { "(0, 1e9]" })]
    Mass { vertex: Option<usize>, value: f64 },
    #[error("{masses} masses for a mesh of {vertices} vertices")]
    MassCount { masses: usize, vertices: usize },
    #[error("every vertex has mass 0 (pinned): nothing can be corrected")]
    AllPinned,
    #[error("time step {0} s is neither 0 (not given) nor in 1e-6..=1 s")]
    Dt(f64),
    #[error("thickness {0} is not a finite number >= 0 (0 = not given)")]
    Thickness(f64),
}
