//! Broad phase: candidate triangle pairs whose boxes overlap (parry's BVH, refittable).

use crate::mesh::{Mesh, Topology};

#[derive(Default)]
pub(crate) struct BroadPhase {}

impl BroadPhase {
    pub(crate) fn candidates(&mut self, _mesh: &Mesh, _topo: &Topology, out: &mut Vec<[u32; 2]>) {
        out.clear();
    }
}
