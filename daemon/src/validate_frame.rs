//! Validation of what arrives over IPC: headers, counts against limits (before any allocation),
//! payload lengths, indices and finiteness. Every failure maps to a wire [`Status`] and a reason.

use crate::settings::Limits;
use untangle_engine::mesh::{Mesh, MeshError};
use untangle_engine::response::{check_dt, Masses, Physics, PhysicsError, SelfContact};
use untangle_proto::{
    mass_mode, self_contact, uv_mode, MeshHeader, StateHeader, Status, MAGIC, PROTOCOL_VERSION,
};

/// Why a mesh or frame was rejected. The text is what the client reads as the reason.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FrameError {
    #[error(
        "bad magic {found:#010x}: expected {MAGIC:#010x} (b\"UNTG\"); is this an untangle client?"
    )]
    BadMagic { found: u32 },
    #[error("protocol version {found}, this daemon speaks {PROTOCOL_VERSION}: update the client or daemon")]
    BadVersion { found: u32 },
    #[error("frame for mesh generation {got} but the daemon holds {}: send the mesh (again) first", have.map_or("none".to_string(), |g| g.to_string()))]
    UnknownGeneration { got: u64, have: Option<u64> },
    #[error("frame has {got} vertices but mesh generation {generation} has {expected}")]
    VertexCountMismatch {
        got: u32,
        expected: usize,
        generation: u64,
    },
    #[error("payload has {len} elements but the header implies {expected}")]
    PayloadSizeMismatch { len: usize, expected: usize },
    #[error("non-finite {what} {index}: {value}")]
    NonFinite {
        what: &'static str,
        index: usize,
        value: f32,
    },
    #[error("triangle {triangle} refers to {what} {index}, but the mesh has {count}")]
    IndexOutOfRange {
        what: &'static str,
        triangle: usize,
        index: u32,
        count: u32,
    },
    #[error("mesh too large: {count} {what} exceed the limit of {limit} (raise `limits.max_{what}` in the daemon's settings)")]
    TooLarge {
        what: &'static str,
        count: u32,
        limit: u32,
    },
    #[error("unknown uv mode {0}: 0 is per-vertex, 1 is per-corner")]
    BadUvMode(u32),
    #[error("per-vertex uvs: uv_count {uvs} must equal vertex_count {vertices}")]
    UvCountMismatch { uvs: u32, vertices: u32 },
    #[error("invalid mesh: {0}")]
    InvalidMesh(#[from] MeshError),
    #[error("analysis failed: {0}")]
    AnalysisFailed(String),
    #[error("unknown mass mode {0}: 0 is none, 1 is one mass for all, 2 is one a vertex")]
    BadMassMode(u32),
    #[error("unknown self_contact {0}: 0 is the simulator's, 1 is the daemon's")]
    BadSelfContact(u32),
    #[error("mesh generation 0 stands for none held: give every mesh a new nonzero generation")]
    BadGeneration,
    #[error("bad physics: {0}")]
    BadPhysics(#[from] PhysicsError),
}

impl FrameError {
    /// The wire status of this error.
    pub fn status(&self) -> Status {
        match self {
            FrameError::BadMagic { .. } => Status::BadMagic,
            FrameError::BadVersion { .. } => Status::BadVersion,
            FrameError::UnknownGeneration { .. } => Status::UnknownGeneration,
            FrameError::VertexCountMismatch { .. } => Status::VertexCountMismatch,
            FrameError::PayloadSizeMismatch { .. } | FrameError::UvCountMismatch { .. } => {
                Status::PayloadSizeMismatch
            }
            FrameError::NonFinite { .. } => Status::NonFinite,
            FrameError::IndexOutOfRange { .. } => Status::IndexOutOfRange,
            FrameError::TooLarge { .. } => Status::MeshTooLarge,
            FrameError::BadUvMode(_) => Status::BadUvMode,
            FrameError::BadGeneration => Status::BadGeneration,
            FrameError::InvalidMesh(MeshError::NonFinite { .. }) => Status::NonFinite,
            FrameError::InvalidMesh(
                MeshError::VertexIndexOutOfRange { .. } | MeshError::UvIndexOutOfRange { .. },
            ) => Status::IndexOutOfRange,
            FrameError::InvalidMesh(MeshError::TooLarge { .. }) => Status::MeshTooLarge,
            FrameError::InvalidMesh(MeshError::PositionCountMismatch { .. }) => {
                Status::VertexCountMismatch
            }
            FrameError::InvalidMesh(_) => Status::InvalidMesh,
            FrameError::AnalysisFailed(_) => Status::AnalysisFailed,
            FrameError::BadMassMode(_)
            | FrameError::BadSelfContact(_)
            | FrameError::BadPhysics(_) => Status::BadPhysics,
        }
    }
}

/// Checks magic and version.
pub fn check_tag(magic: u32, version: u32) -> Result<(), FrameError> {
    if magic != MAGIC {
        return Err(FrameError::BadMagic { found: magic });
    }
    if version != PROTOCOL_VERSION {
        return Err(FrameError::BadVersion { found: version });
    }
    Ok(())
}

/// Checks a state header and its payload length (in `f32`s) against the mesh held, if any
/// (`(generation, vertex count)`).
pub fn check_state(
    h: &StateHeader,
    payload_len: usize,
    held: Option<(u64, usize)>,
) -> Result<(), FrameError> {
    check_tag(h.magic, h.version)?;
    let (generation, nv) = match held {
        Some((g, nv)) if g == h.generation => (g, nv),
        _ => {
            return Err(FrameError::UnknownGeneration {
                got: h.generation,
                have: held.map(|(g, _)| g),
            })
        }
    };
    if h.vertex_count as usize != nv {
        return Err(FrameError::VertexCountMismatch {
            got: h.vertex_count,
            expected: nv,
            generation,
        });
    }
    let expected = nv * 3;
    if payload_len != expected {
        return Err(FrameError::PayloadSizeMismatch {
            len: payload_len,
            expected,
        });
    }
    check_dt(h.dt as f64)?;
    Ok(())
}

/// Checks that every position value is finite (without copying them): the first NaN or infinity
/// is the error, named by its vertex.
pub fn check_finite(flat: &[f32]) -> Result<(), FrameError> {
    // Branch-free over blocks, so that the compiler vectorises it; the first offender is looked
    // for only on the error path.
    let bad = flat.chunks(1024).any(|c| {
        c.iter().fold(0u32, |b, x| {
            b | u32::from(x.to_bits() & 0x7f80_0000 == 0x7f80_0000)
        }) != 0
    });
    match bad
        .then(|| flat.iter().position(|x| !x.is_finite()))
        .flatten()
    {
        Some(i) => Err(FrameError::NonFinite {
            what: "position of vertex",
            index: i / 3,
            value: flat[i],
        }),
        None => Ok(()),
    }
}

/// Checks a mesh header against the limits and the payload length (in `u32` words), then decodes
/// the payload into `mesh` (positions zeroed) and the declared masses, time step and thickness
/// into `physics`. Nothing is allocated before the counts pass the limits and match the payload.
pub fn decode_mesh(
    h: &MeshHeader,
    words: &[u32],
    limits: &Limits,
    mesh: &mut Mesh,
    physics: &mut Physics,
) -> Result<(), FrameError> {
    check_tag(h.magic, h.version)?;
    if h.generation == 0 {
        return Err(FrameError::BadGeneration);
    }
    let limit = |what, count: u32, limit: u32| {
        if count > limit {
            Err(FrameError::TooLarge { what, count, limit })
        } else {
            Ok(())
        }
    };
    limit("vertices", h.vertex_count, limits.max_vertices)?;
    limit("triangles", h.triangle_count, limits.max_triangles)?;
    limit("uvs", h.uv_count, limits.max_uvs)?;
    if h.uv_mode != uv_mode::PER_VERTEX && h.uv_mode != uv_mode::PER_CORNER {
        return Err(FrameError::BadUvMode(h.uv_mode));
    }
    if h.uv_mode == uv_mode::PER_VERTEX && h.uv_count != h.vertex_count {
        return Err(FrameError::UvCountMismatch {
            uvs: h.uv_count,
            vertices: h.vertex_count,
        });
    }
    if !matches!(
        h.mass_mode,
        mass_mode::NONE | mass_mode::UNIFORM | mass_mode::PER_VERTEX
    ) {
        return Err(FrameError::BadMassMode(h.mass_mode));
    }
    let contact = match h.self_contact {
        self_contact::SIMULATOR => SelfContact::Simulator,
        self_contact::DAEMON => SelfContact::Daemon,
        other => return Err(FrameError::BadSelfContact(other)),
    };
    let expected = h.payload_words().ok_or(FrameError::BadUvMode(h.uv_mode))?;
    if words.len() != expected {
        return Err(FrameError::PayloadSizeMismatch {
            len: words.len(),
            expected,
        });
    }
    let nt = h.triangle_count as usize;
    let (tri_words, rest) = words.split_at(nt * 3);
    let (corner_words, rest) = if h.uv_mode == uv_mode::PER_CORNER {
        rest.split_at(nt * 3)
    } else {
        rest.split_at(0)
    };
    let (uv_words, mass_words) = rest.split_at(2 * h.uv_count as usize);
    for (t, tri) in tri_words.chunks_exact(3).enumerate() {
        for &v in tri {
            if v >= h.vertex_count {
                return Err(FrameError::IndexOutOfRange {
                    what: "vertex",
                    triangle: t,
                    index: v,
                    count: h.vertex_count,
                });
            }
        }
        if tri[0] == tri[1] || tri[1] == tri[2] || tri[0] == tri[2] {
            return Err(FrameError::InvalidMesh(MeshError::ZeroArea {
                triangle: t,
                vertices: [tri[0], tri[1], tri[2]],
            }));
        }
    }
    for (t, tri) in corner_words.chunks_exact(3).enumerate() {
        for &u in tri {
            if u >= h.uv_count {
                return Err(FrameError::IndexOutOfRange {
                    what: "uv",
                    triangle: t,
                    index: u,
                    count: h.uv_count,
                });
            }
        }
    }
    for (i, &bits) in uv_words.iter().enumerate() {
        let x = f32::from_bits(bits);
        if !x.is_finite() {
            return Err(FrameError::NonFinite {
                what: "uv",
                index: i / 2,
                value: x,
            });
        }
    }
    mesh.triangles.clear();
    mesh.triangles
        .extend(tri_words.chunks_exact(3).map(|c| [c[0], c[1], c[2]]));
    mesh.tri_uvs.clear();
    if h.uv_mode == uv_mode::PER_CORNER {
        mesh.tri_uvs
            .extend(corner_words.chunks_exact(3).map(|c| [c[0], c[1], c[2]]));
    } else {
        mesh.tri_uvs.extend_from_slice(&mesh.triangles);
    }
    mesh.uvs.clear();
    mesh.uvs.extend(
        uv_words
            .chunks_exact(2)
            .map(|c| [f32::from_bits(c[0]) as f64, f32::from_bits(c[1]) as f64]),
    );
    mesh.positions.clear();
    mesh.positions.resize(h.vertex_count as usize, [0.0; 3]);
    if mesh.triangles.is_empty() || mesh.positions.is_empty() {
        return Err(FrameError::InvalidMesh(MeshError::Empty));
    }
    *physics = Physics {
        masses: match h.mass_mode {
            mass_mode::UNIFORM => Masses::Uniform(h.mass as f64),
            mass_mode::PER_VERTEX => Masses::PerVertex(
                mass_words
                    .iter()
                    .map(|&b| f32::from_bits(b) as f64)
                    .collect(),
            ),
            _ => Masses::Unknown,
        },
        dt: h.dt as f64,
        thickness: h.thickness as f64,
        self_contact: contact,
    };
    physics.check(mesh.vertex_count())?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn quad_words() -> (MeshHeader, Vec<u32>) {
        let h = MeshHeader::new(7, 4, 2, 4, uv_mode::PER_VERTEX);
        let mut w = vec![0, 1, 2, 0, 2, 3];
        for uv in [[0.0f32, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]] {
            w.push(uv[0].to_bits());
            w.push(uv[1].to_bits());
        }
        (h, w)
    }

    #[test]
    fn a_good_mesh_decodes() {
        let (h, w) = quad_words();
        let mut m = Mesh::default();
        decode_mesh(&h, &w, &Limits::default(), &mut m, &mut Physics::default()).unwrap();
        assert_eq!(m.triangles, vec![[0, 1, 2], [0, 2, 3]]);
        assert_eq!(m.tri_uvs, m.triangles);
        assert_eq!(m.uvs[2], [1.0, 1.0]);
        assert_eq!(m.positions.len(), 4);
    }

    #[test]
    fn limits_are_checked_before_the_payload() {
        let (mut h, w) = quad_words();
        h.vertex_count = u32::MAX;
        let mut m = Mesh::default();
        let e =
            decode_mesh(&h, &w, &Limits::default(), &mut m, &mut Physics::default()).unwrap_err();
        assert_eq!(e.status(), Status::MeshTooLarge);
        assert!(m.positions.capacity() == 0);
    }

    #[test]
    fn bad_meshes_get_their_status() {
        let lim = Limits::default();
        let mut m = Mesh::default();
        let (h, mut w) = quad_words();
        w[4] = 9;
        assert_eq!(
            decode_mesh(&h, &w, &lim, &mut m, &mut Physics::default())
                .unwrap_err()
                .status(),
            Status::IndexOutOfRange
        );
        let (h, mut w) = quad_words();
        w[6] = f32::NAN.to_bits();
        assert_eq!(
            decode_mesh(&h, &w, &lim, &mut m, &mut Physics::default())
                .unwrap_err()
                .status(),
            Status::NonFinite
        );
        let (h, w) = quad_words();
        assert_eq!(
            decode_mesh(&h, &w[1..], &lim, &mut m, &mut Physics::default())
                .unwrap_err()
                .status(),
            Status::PayloadSizeMismatch
        );
        let (mut h, w) = quad_words();
        h.magic = 1;
        assert_eq!(
            decode_mesh(&h, &w, &lim, &mut m, &mut Physics::default())
                .unwrap_err()
                .status(),
            Status::BadMagic
        );
        let (mut h, w) = quad_words();
        h.version = 99;
        assert_eq!(
            decode_mesh(&h, &w, &lim, &mut m, &mut Physics::default())
                .unwrap_err()
                .status(),
            Status::BadVersion
        );
        let (mut h, w) = quad_words();
        h.uv_mode = 5;
        assert_eq!(
            decode_mesh(&h, &w, &lim, &mut m, &mut Physics::default())
                .unwrap_err()
                .status(),
            Status::BadUvMode
        );
        let (mut h, w) = quad_words();
        h.self_contact = 2;
        let e = decode_mesh(&h, &w, &lim, &mut m, &mut Physics::default()).unwrap_err();
        assert_eq!(e.status(), Status::BadPhysics);
        assert!(e.to_string().contains("self_contact 2"), "{e}");
    }

    #[test]
    fn self_contact_is_decoded() {
        let (mut h, w) = quad_words();
        let mut m = Mesh::default();
        let mut p = Physics::default();
        decode_mesh(&h, &w, &Limits::default(), &mut m, &mut p).unwrap();
        assert_eq!(p.self_contact, SelfContact::Simulator);
        h.self_contact = self_contact::DAEMON;
        decode_mesh(&h, &w, &Limits::default(), &mut m, &mut p).unwrap();
        assert_eq!(p.self_contact, SelfContact::Daemon);
    }

    #[test]
    fn repeated_corners_are_rejected_when_the_mesh_arrives() {
        let (h, mut w) = quad_words();
        w[1] = 0;
        let e = decode_mesh(
            &h,
            &w,
            &Limits::default(),
            &mut Mesh::default(),
            &mut Physics::default(),
        )
        .unwrap_err();
        assert_eq!(e.status(), Status::InvalidMesh);
        assert!(e.to_string().contains("triangle 0"), "{e}");
    }

    proptest::proptest! {
        /// Any header and payload: an error or a mesh whose topology builds, never a panic.
        #[test]
        fn arbitrary_mesh_samples_never_panic(
            nv in 0u32..12, nt in 0u32..12, nu in 0u32..14, mode in 0u32..3,
            magic_ok in proptest::bool::weighted(0.9),
            words in proptest::collection::vec(proptest::prelude::any::<u32>(), 0..80),
            small in proptest::collection::vec(0u32..14, 0..80),
            use_small in proptest::bool::ANY,
            fit in proptest::bool::weighted(0.75),
        ) {
            let mut h = MeshHeader::new(1, nv, nt, nu, mode);
            if !magic_ok {
                h.magic = 0;
            }
            let mut w = if use_small { small } else { words };
            // Mostly a payload of the length the header implies, so that many samples get past
            // the size check to the index and topology checks.
            if let (true, Some(len)) = (fit, h.payload_words()) {
                w.resize(len, 1);
            }
            let mut m = Mesh::default();
            let limits = Limits { max_vertices: 10, max_triangles: 10, max_uvs: 12 };
            if decode_mesh(&h, &w, &limits, &mut m, &mut Physics::default()).is_ok() {
                proptest::prop_assert_eq!(m.positions.len(), nv as usize);
                proptest::prop_assert_eq!(m.triangles.len(), nt as usize);
                proptest::prop_assert_eq!(m.tri_uvs.len(), m.triangles.len());
                proptest::prop_assert!(
                    m.tri_uvs.iter().flatten().all(|&u| (u as usize) < m.uvs.len()),
                    "a corner names a uv the mesh lacks: {:?} with {} uvs", m.tri_uvs, m.uvs.len()
                );
                let topo = untangle_engine::mesh::Topology::build(&m);
                proptest::prop_assert!(topo.is_ok(), "decoded, but the topology fails: {:?}", topo.err());
            }
        }
    }

    #[test]
    fn state_checks() {
        let h = StateHeader::new(3, 10, 4, 1, 0);
        assert!(check_state(&h, 12, Some((3, 4))).is_ok());
        assert_eq!(
            check_state(&h, 12, None).unwrap_err().status(),
            Status::UnknownGeneration
        );
        assert_eq!(
            check_state(&h, 12, Some((2, 4))).unwrap_err().status(),
            Status::UnknownGeneration
        );
        assert_eq!(
            check_state(&h, 15, Some((3, 5))).unwrap_err().status(),
            Status::VertexCountMismatch
        );
        assert_eq!(
            check_state(&h, 11, Some((3, 4))).unwrap_err().status(),
            Status::PayloadSizeMismatch
        );
        let e = check_finite(&[0.0, 1.0, 2.0, 3.0, f32::INFINITY, 5.0]).unwrap_err();
        assert_eq!(
            e,
            FrameError::NonFinite {
                what: "position of vertex",
                index: 1,
                value: f32::INFINITY
            }
        );
        // Offenders in two different blocks: the first one is named.
        let mut bad: Vec<f32> = (0..3 * 40_000).map(|i| i as f32 * 0.25 - 7.0).collect();
        check_finite(&bad).unwrap();
        bad[3 * 39_990 + 1] = f32::NAN;
        bad[3 * 20_000 + 2] = f32::NEG_INFINITY;
        assert_eq!(
            check_finite(&bad).unwrap_err(),
            FrameError::NonFinite {
                what: "position of vertex",
                index: 20_000,
                value: f32::NEG_INFINITY
            }
        );
    }
}
