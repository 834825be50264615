//! Classification: parameter-domain paths, kinds, splitting, partners.

use super::{chains::Chain, Path, Segment};
use crate::mesh::{Mesh, Topology};

pub(crate) fn classify(
    _mesh: &Mesh,
    _topo: &Topology,
    _segments: &[Segment],
    _chains: &[Chain],
) -> Vec<Path> {
    Vec::new()
}
