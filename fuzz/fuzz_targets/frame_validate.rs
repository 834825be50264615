//! The daemon's checks of what arrives over IPC (`daemon/src/validate_frame.rs`): `decode_mesh`
//! on an arbitrary mesh header and payload, then `check_state`, `check_finite` and the analysis'
//! `Analyzer::load` (what the daemon runs on a frame) on an arbitrary state header and
//! positions for the mesh held. No panic; nothing allocated beyond
//! libFuzzer's limit (counts up to `u32::MAX` against limits taken from the input); and what
//! passes is what the header said: counts, index ranges, finite values.
#![no_main]

use libfuzzer_sys::fuzz_target;
use untangle_engine::gia::Analyzer;
use untangle_engine::mesh::{validate, Mesh, MeshError, Topology};
use untangle_daemon::{check_finite, check_state, check_tag, decode_mesh, FrameError, Limits};
use untangle_proto::{MeshHeader, StateHeader, MAGIC, PROTOCOL_VERSION};

struct Input<'a>(&'a [u8]);

impl Input<'_> {
    fn byte(&mut self) -> u8 {
        let (b, rest) = self.0.split_first().map_or((0, &[][..]), |(b, r)| (*b, r));
        self.0 = rest;
        b
    }
    fn u32(&mut self) -> u32 {
        u32::from_le_bytes([self.byte(), self.byte(), self.byte(), self.byte()])
    }
    fn u64(&mut self) -> u64 {
        u64::from(self.u32()) | (u64::from(self.u32()) << 32)
    }
    /// A count: usually small, sometimes any `u32` (to reach the limits).
    fn count(&mut self) -> u32 {
        let c = self.byte();
        if c >= 0xf0 {
            self.u32()
        } else {
            u32::from(c % 20)
        }
    }
    /// Magic and version: usually right, sometimes anything.
    fn tag(&mut self) -> (u32, u32) {
        let c = self.byte();
        let magic = if c & 0x30 == 0x30 { self.u32() } else { MAGIC };
        let version = if c & 0xc0 == 0xc0 {
            self.u32()
        } else {
            PROTOCOL_VERSION
        };
        (magic, version)
    }
    /// A payload word: a small index, or any bit pattern.
    fn word(&mut self, small: bool) -> u32 {
        if small {
            u32::from(self.byte() % 24)
        } else {
            self.u32()
        }
    }
}

fuzz_target!(|data: &[u8]| {
    let mut input = Input(data);
    let (magic, version) = input.tag();
    let _ = check_tag(magic, version);

    // ---- the mesh sample ----
    // The limits are the daemon's own (trusted) settings; a header may claim anything up to
    // `u32::MAX` against them. Up to 2^16 here: an accepted mesh allocates its vertex count.
    let limits = Limits {
        max_vertices: input.count().min(1 << 16),
        max_triangles: input.count().min(1 << 16),
        max_uvs: input.count().min(1 << 16),
    };
    let mut h = MeshHeader::new(input.u64(), input.count(), input.count(), input.count(), 0);
    (h.magic, h.version) = (magic, version);
    h.uv_mode = u32::from(input.byte() % 3);
    let shape = input.byte();
    let small = shape & 1 == 0;
    h.mass_mode = u32::from(input.byte() % 4);
    h.mass = f32::from_bits(input.word(small));
    h.dt = f32::from_bits(input.word(small));
    h.thickness = f32::from_bits(input.word(small));
    // Usually a payload of the implied length (so decoding gets past the size check), sometimes
    // whatever the input has left.
    let len = match h.payload_words() {
        Some(n) if shape & 6 != 6 && n <= 4096 => n,
        _ => input.0.len() / 4,
    };
    let words: Vec<u32> = (0..len).map(|_| input.word(small)).collect();
    let mut mesh = Mesh::default();
    let mut physics = untangle_engine::response::Physics::default();
    let decoded = decode_mesh(&h, &words, &limits, &mut mesh, &mut physics);
    let _ = decoded.as_ref().map_err(|e| (e.status(), e.to_string()));
    let held = match decoded {
        Ok(()) => {
            let (nv, nt) = (h.vertex_count as usize, h.triangle_count as usize);
            assert!(
                h.vertex_count <= limits.max_vertices && h.triangle_count <= limits.max_triangles
            );
            assert_eq!((mesh.positions.len(), mesh.triangles.len()), (nv, nt));
            assert_eq!(mesh.tri_uvs.len(), nt);
            assert!(mesh.triangles.iter().flatten().all(|&v| (v as usize) < nv));
            assert!(mesh
                .tri_uvs
                .iter()
                .flatten()
                .all(|&u| (u as usize) < mesh.uvs.len()));
            assert!(mesh.uvs.iter().flatten().all(|x| x.is_finite()));
            let _ = Topology::build(&mesh);
            Some((h.generation, nv))
        }
        Err(_) => None,
    };
    let held = if input.byte() & 1 == 0 {
        held
    } else {
        Some((input.u64(), input.count() as usize))
    };

    // ---- a state sample for the mesh held ----
    let (magic, version) = input.tag();
    let generation = match (input.byte() % 4, held) {
        (0, _) | (_, None) => input.u64(),
        (_, Some((g, _))) => g,
    };
    let vertex_count = match (input.byte() % 4, held) {
        (0, _) | (_, None) => input.count(),
        (_, Some((_, nv))) => nv as u32,
    };
    let mut s = StateHeader::new(generation, input.u64(), vertex_count, input.u32(), 0);
    (s.magic, s.version) = (magic, version);
    let shape = input.byte();
    let len = if shape & 1 == 0 {
        3 * vertex_count.min(4096) as usize
    } else {
        input.0.len() / 4
    };
    let flat: Vec<f32> = (0..len)
        .map(|_| {
            if shape & 2 == 0 {
                f32::from(input.byte() % 8) - 4.0
            } else {
                f32::from_bits(input.u32())
            }
        })
        .collect();
    match check_state(&s, flat.len(), held) {
        Ok(()) => {
            let (g, nv) = held.expect("a state passed without a mesh held");
            assert_eq!(
                (s.generation, s.vertex_count as usize, flat.len()),
                (g, nv, 3 * nv)
            );
            if mesh.positions.len() != nv {
                return; // `held` was made up, not the decoded mesh
            }
            // The daemon's two loads: the check of `serve --no-analysis`, and the analysis'.
            let checked = check_finite(&flat);
            let loaded = Analyzer::default().load(&flat, &mut mesh, false).map(drop);
            let widened_exactly = |mesh: &Mesh| {
                for (p, c) in mesh.positions.iter().zip(flat.chunks_exact(3)) {
                    assert_eq!(*p, [c[0] as f64, c[1] as f64, c[2] as f64]);
                }
            };
            match (checked, loaded) {
                (Ok(()), Ok(())) => {
                    widened_exactly(&mesh);
                    let _ = validate(&mesh);
                }
                // A frame with collinear corners: still loaded in full, then refused.
                (Ok(()), Err(MeshError::ZeroArea { .. })) => widened_exactly(&mesh),
                (
                    Err(FrameError::NonFinite { index, .. }),
                    Err(MeshError::NonFinite { index: i, .. }),
                ) => {
                    assert_eq!(index, i, "both loads name the same first vertex");
                    assert!(flat[3 * index..3 * index + 3]
                        .iter()
                        .any(|x| !x.is_finite()));
                    assert!(flat[..3 * index].iter().all(|x| x.is_finite()));
                }
                (c, l) => panic!("the loads disagree: {c:?} / {l:?}"),
            }
        }
        Err(e) => {
            let _ = (e.status(), e.to_string());
        }
    }
});
