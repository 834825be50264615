//! The CCD-disable mask: one `u32` of flags per vertex. A simulator running collision
//! prevention (continuous collision detection) next to the untangling switches CCD off for every
//! vertex whose flags are nonzero, so wrong-side cloth can cross back through the cloth it is
//! tangled with.
//!
//! | bit | name | set on |
//! |---|---|---|
//! | `1` | [`INSIDE`] | every inside vertex of any path (the wrong-side cloth) |
//! | `2` | [`NEAR_PATH`] | the band around the intersection lines: the vertices of every intersecting triangle, grown by `band_rings` edge rings and by `band_width` world units along edges |
//! | `4` | [`BOUNDARY_PUSH`] | every vertex receiving a BI/BI boundary-push force (both sides) |
//! | `8` | [`SETTLING`] | vertices of a path that cleared in the last frames, held apart (physical units only) |
//!
//! The bits are `untangle_proto::flags`, the wire's one definition. Other bits are reserved and
//! always zero.

use super::{ResponseSettings, Touched};
use crate::gia::Analysis;
use crate::mesh::{Mesh, Topology};
use crate::vec3::Vec3;
use std::cmp::Ordering;
use std::collections::BinaryHeap;

/// The vertex is in an inside region (the wrong-side cloth).
pub const INSIDE: u32 = untangle_proto::flags::INSIDE;
/// The vertex is in the band around the intersection lines.
pub const NEAR_PATH: u32 = untangle_proto::flags::NEAR_PATH;
/// The vertex receives a boundary-push force (a BI/BI pair).
pub const BOUNDARY_PUSH: u32 = untangle_proto::flags::BOUNDARY_PUSH;
/// The vertex belonged to a path that cleared in the last frames and is held apart from the
/// sheet it crossed (physical units only, see `track`).
pub const SETTLING: u32 = untangle_proto::flags::SETTLING;

/// Scratch for the band's ring search and metric search, reused between frames.
#[derive(Clone, Debug, Default)]
pub(crate) struct BandScratch {
    /// Per vertex: the stamp of the frame that last reached it.
    stamp: Vec<u32>,
    /// Per vertex: the stamp of the frame whose metric search last reached it.
    mstamp: Vec<u32>,
    /// Per vertex: the distance found this frame (valid when `mstamp` matches).
    dist: Vec<f64>,
    frame: u32,
    ring: Vec<u32>,
    next: Vec<u32>,
    heap: BinaryHeap<Entry>,
}

#[derive(Clone, Copy, Debug, PartialEq)]
struct Entry(f64, u32);
impl Eq for Entry {}
impl PartialOrd for Entry {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for Entry {
    fn cmp(&self, o: &Self) -> Ordering {
        // Min-heap on distance.
        o.0.total_cmp(&self.0).then(o.1.cmp(&self.1))
    }
}

impl BandScratch {
    fn begin(&mut self, nv: usize) {
        if self.stamp.len() != nv {
            self.stamp.clear();
            self.stamp.resize(nv, 0);
            self.mstamp.clear();
            self.mstamp.resize(nv, 0);
            self.dist.clear();
            self.dist.resize(nv, f64::INFINITY);
            self.frame = 0;
        }
        self.frame = self.frame.wrapping_add(1);
        if self.frame == 0 {
            self.stamp.iter_mut().for_each(|s| *s = 0);
            self.mstamp.iter_mut().for_each(|s| *s = 0);
            self.frame = 1;
        }
    }
}

/// Sets [`INSIDE`] on every inside vertex of `analysis`.
pub(crate) fn mark_inside(analysis: &Analysis, flags: &mut [u32], touched: &mut Touched) {
    for p in &analysis.paths {
        for &v in &p.inside_vertices {
            if let Some(f) = flags.get_mut(v as usize) {
                *f |= INSIDE;
                touched.touch(v);
            }
        }
    }
}

/// Sets [`NEAR_PATH`] on the band around the intersecting triangles.
pub(crate) fn mark_band(
    mesh: &Mesh,
    topo: &Topology,
    analysis: &Analysis,
    settings: &ResponseSettings,
    flags: &mut [u32],
    touched: &mut Touched,
    s: &mut BandScratch,
) {
    let nv = mesh.vertex_count();
    s.begin(nv);
    let frame = s.frame;
    s.ring.clear();
    s.heap.clear();
    for pair in &analysis.intersecting_pairs {
        for &t in pair {
            let Some(tri) = mesh.triangles.get(t as usize) else {
                continue;
            };
            for &v in tri {
                if (v as usize) < nv && s.stamp[v as usize] != frame {
                    s.stamp[v as usize] = frame;
                    s.mstamp[v as usize] = frame;
                    s.dist[v as usize] = 0.0;
                    s.ring.push(v);
                    flags[v as usize] |= NEAR_PATH;
                    touched.touch(v);
                }
            }
        }
    }
    if settings.band_width > 0.0 {
        // Metric band: Dijkstra along edges from the seeds, up to `band_width`.
        for &v in &s.ring {
            s.heap.push(Entry(0.0, v));
        }
        while let Some(Entry(d, v)) = s.heap.pop() {
            if d > s.dist[v as usize] {
                continue;
            }
            flags[v as usize] |= NEAR_PATH;
            touched.touch(v);
            let pv = mesh.positions[v as usize];
            for &e in topo.vertex_edges(v) {
                let w = topo.other_vertex(e, v);
                let pw = mesh.positions[w as usize];
                let nd = d + (Vec3(pw) - Vec3(pv)).norm();
                if nd <= settings.band_width
                    && (s.mstamp[w as usize] != frame || nd < s.dist[w as usize])
                {
                    s.mstamp[w as usize] = frame;
                    s.dist[w as usize] = nd;
                    s.heap.push(Entry(nd, w));
                }
            }
        }
    }
    // Topological band: `band_rings` rings of edge neighbours around the seeds.
    for _ in 0..settings.band_rings {
        s.next.clear();
        for &v in &s.ring {
            for &e in topo.vertex_edges(v) {
                let w = topo.other_vertex(e, v);
                if s.stamp[w as usize] != frame {
                    s.stamp[w as usize] = frame;
                    s.next.push(w);
                }
                flags[w as usize] |= NEAR_PATH;
                touched.touch(w);
            }
        }
        std::mem::swap(&mut s.ring, &mut s.next);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::response::test_meshes::push_sheet;

    fn sheet() -> (Mesh, Topology) {
        let mut m = Mesh::default();
        push_sheet(&mut m, 9, |_, _| 0.0);
        let t = Topology::build(&m).unwrap();
        (m, t)
    }

    #[test]
    fn band_grows_by_rings_and_by_width() {
        let (m, topo) = sheet();
        // One "intersecting" triangle in the middle of the 9x9 grid: the square (4,4)-(5,5).
        let t = (4 * 8 + 4) * 2;
        let a = Analysis {
            intersecting_pairs: vec![[t as u32, t as u32 + 1]],
            ..Default::default()
        };
        let mut st = BandScratch::default();
        let count = |rings, width| {
            let s = ResponseSettings {
                band_rings: rings,
                band_width: width,
                ..Default::default()
            };
            let mut flags = vec![0u32; m.vertex_count()];
            let mut st = st.clone();
            let mut t = Touched::default();
            t.reset(m.vertex_count());
            mark_band(&m, &topo, &a, &s, &mut flags, &mut t, &mut st);
            assert_eq!(t.list().len(), flags.iter().filter(|&&f| f != 0).count());
            assert!(flags.iter().all(|&f| f & !NEAR_PATH == 0));
            flags.iter().filter(|&&f| f != 0).count()
        };
        assert_eq!(count(0, 0.0), 4);
        // One ring around a grid square (diagonals run along +u+v): the 4x4 block around it
        // minus the two corners no diagonal reaches.
        assert_eq!(count(1, 0.0), 14);
        // Edge length is 0.25: width 0.25 reaches axis neighbours, not diagonal ones (0.35).
        assert_eq!(count(0, 0.25), 12);
        // Repeated frames give the same result (stamps are per frame).
        let s = ResponseSettings::default();
        let mut f1 = vec![0u32; m.vertex_count()];
        let mut f2 = vec![0u32; m.vertex_count()];
        let mut t = Touched::default();
        t.reset(m.vertex_count());
        mark_band(&m, &topo, &a, &s, &mut f1, &mut t, &mut st);
        mark_band(&m, &topo, &a, &s, &mut f2, &mut t, &mut st);
        assert_eq!(f1, f2);
    }
}
