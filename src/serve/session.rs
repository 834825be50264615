//! Per-mesh state kept across frames: the decoded mesh (its positions buffer reused every frame),
//! its topology (built once per generation) and the processor's incremental state.

use super::process::FrameProcessor;
use super::settings::Limits;
use super::validate_frame::{decode_mesh, load_positions, FrameError};
use crate::mesh::{Mesh, Topology};
use untangle_proto::MeshHeader;

/// The mesh generation the daemon holds.
pub struct MeshState {
    pub generation: u64,
    pub mesh: Mesh,
    pub topo: Topology,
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
        decode_mesh(h, words, limits, &mut mesh)?;
        let topo = Topology::build(&mesh)?;
        processor.set_mesh(&mesh, &topo);
        Ok(MeshState {
            generation: h.generation,
            mesh,
            topo,
        })
    }

    /// `(generation, vertex count)`.
    pub fn key(&self) -> (u64, usize) {
        (self.generation, self.mesh.vertex_count())
    }

    /// Loads a frame's positions into the reused buffer (a large frame on the rayon pool when
    /// `parallel`).
    pub fn load(&mut self, flat: &[f32], parallel: bool) -> Result<(), FrameError> {
        load_positions(flat, &mut self.mesh, parallel)
    }
}
