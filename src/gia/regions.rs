//! Inside regions by parallel flood fill.

use super::Path;
use crate::mesh::{Mesh, Topology};

pub(crate) fn inside_regions(_mesh: &Mesh, _topo: &Topology, _paths: &mut [Path]) {}
