//! Exact triangle/triangle intersection with labelled end points.

use super::Segment;
use crate::mesh::{Mesh, Topology};

pub(crate) fn intersect_pairs(_mesh: &Mesh, _topo: &Topology, _pairs: &[[u32; 2]]) -> Vec<Segment> {
    Vec::new()
}
