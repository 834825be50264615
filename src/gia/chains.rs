//! Path assembly: world chains of segments joined by end point labels.

use super::Segment;
use crate::mesh::Topology;

pub(crate) struct Chain {}

pub(crate) fn assemble(_topo: &Topology, _segments: &[Segment]) -> Vec<Chain> {
    Vec::new()
}
