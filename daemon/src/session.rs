//! Per-mesh state kept across frames: the decoded mesh (its positions buffer reused every frame,
//! loaded by the processor),
//! its topology (built once per generation) and the processor's incremental state.

use crate::process::FrameProcessor;
use crate::settings::Limits;
use crate::validate_frame::{decode_mesh, FrameError};
use untangle_engine::mesh::{Mesh, Topology};
use untangle_engine::response::Physics;
use untangle_proto::MeshHeader;

/// The mesh generation the daemon holds.
pub struct MeshState {
    pub generation: u64,
    pub mesh: Mesh,
    pub topo: Topology,
    /// What the client declared of its simulator.
    pub physics: Physics,
}

impl MeshState {
    /// Decodes and checks a mesh sample, builds its topology and tells the processor.
    pub fn from_sample(
        h: &MeshHeader,
        words: &[u32],
        limits: &Limits,
        processor: &mut dyn FrameProcessor,
    ) -> Result<MeshState, FrameError> {
        let mut mesh = Mesh::default();
        let mut physics = Physics::default();
        decode_mesh(h, words, limits, &mut mesh, &mut physics)?;
        let topo = Topology::build(&mesh)?;
        processor.set_mesh(&mesh, &topo);
        processor.set_physics(&physics);
        Ok(MeshState {
            generation: h.generation,
            mesh,
            topo,
            physics,
        })
    }

    /// `(generation, vertex count)`.
    pub fn key(&self) -> (u64, usize) {
        (self.generation, self.mesh.vertex_count())
    }
}
