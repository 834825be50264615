//! Unfolding a crease folded through itself (physical units): pulls along triangle normals for
//! the intersecting pairs of a stalled path with a loop vertex whose two triangles are
//! neighbours in the mesh (they share a vertex, or an edge joins them).
//!
//! A sharp crease that folds past flat makes triangles a ring or two apart pass through each
//! other at a loop vertex (LL, BLI, and the halves of an EIGHT). Their inside regions hold few
//! vertices or none, so the path's own pulls join sample points of neighbouring triangles,
//! which share corners: what they ask is mostly stretch, which a simulator's stiff edges undo.
//! What separates such a pair is a bend: two triangles stop meeting when one lies wholly on one
//! side of the other's plane. So for each pair `(t1, t2)` and each way round:
//!
//! - the corners of `t1` not in `t2` are split by `t2`'s plane: with two such corners (the
//!   triangles share a vertex) the nearer one, with three the one alone on its side;
//! - that corner is pulled across the plane along `t2`'s normal, by its distance plus the gap,
//!   against the point of `t2` below it (so momentum is conserved by the solve).
//!
//! Only a path whose own pulls have stalled gets these: one whose closed-loop gain has risen to
//! `gain_max` (it has not shrunk for several frames at the largest gain, see [`super::track`]).
//! A crease a simulator's own dynamics or the path's pulls are already taking apart is left to
//! them: on Newton's VBD cloth with its self-contact on, unfolding every such pair from its
//! first frame on ended more runs tangled than it cleared. And only for a simulator that
//! handles its own cloth-cloth contact ([`super::SelfContact::Simulator`]): there, contacts
//! just outside the flagged band hold the folded flaps where they are and the path's pulls
//! stall; with the daemon keeping the layers apart the path's pulls alone take such creases
//! apart, and on the bundled mock without collision the unfolding pulls kept two flaps whose
//! far corners nearly coincide crossing back and forth.
//!
//! Both ways round are pulled, each with half the goal (a way round that does not apply, both
//! corners already on one side, gives nothing and the other takes the whole goal): choosing the
//! shorter one alone flips between the two from frame to frame on a velocity-based simulator,
//! each undoing the other. The pulls carry their path's id, so its closed-loop gain and the
//! step bound apply to them as to the path's other pulls (see [`super::correct`]).

use super::correct::{Corners, Pull};
use crate::gia::Analysis;
use crate::mesh::{Mesh, Topology};
use crate::vec3::Vec3;

/// Appends the unfolding pulls of `analysis` (see the module docs) for the paths `stalled`
/// says yes to. `gap`: how far past the plane a pulled corner aims, in world units.
pub(crate) fn unfold_pulls(
    mesh: &Mesh,
    topo: &Topology,
    analysis: &Analysis,
    gap: f64,
    stalled: impl Fn(u32) -> bool,
    pulls: &mut Vec<Pull>,
) {
    // The first path with a loop vertex holding each segment.
    let mut path_of = vec![u32::MAX; analysis.segments.len()];
    for p in analysis
        .paths
        .iter()
        .filter(|p| !p.loop_vertices.is_empty())
    {
        for &s in &p.segments {
            if let Some(slot) = path_of.get_mut(s as usize) {
                if *slot == u32::MAX {
                    *slot = p.id as u32;
                }
            }
        }
    }
    let joined = |x: u32, y: u32| {
        topo.vertex_edges(x)
            .iter()
            .any(|&e| topo.other_vertex(e, x) == y)
    };
    for (seg, &path) in analysis.segments.iter().zip(&path_of) {
        if path == u32::MAX || !stalled(path) {
            continue;
        }
        let [t1, t2] = seg.tris;
        let (Some(&a), Some(&b)) = (
            mesh.triangles.get(t1 as usize),
            mesh.triangles.get(t2 as usize),
        ) else {
            continue;
        };
        let shared = a.iter().filter(|v| b.contains(v)).count();
        let neighbours =
            shared == 1 || (shared == 0 && a.iter().any(|&x| b.iter().any(|&y| joined(x, y))));
        if !neighbours {
            continue;
        }
        let ways = [across(mesh, a, b, t2, gap), across(mesh, b, a, t1, gap)];
        let k = ways.iter().flatten().count() as f64;
        for pull in ways.into_iter().flatten() {
            pulls.push(Pull {
                path,
                goal: pull.goal.map(|g| g / k),
                ..pull
            });
        }
    }
}

/// The pull that carries a corner of `own` across the plane of `other` (triangle `other_id`) to
/// the side of its other far corners, or `None` when they are all on one side already (or a
/// corner lies exactly in the plane, or `other` is degenerate).
fn across(mesh: &Mesh, own: [u32; 3], other: [u32; 3], other_id: u32, gap: f64) -> Option<Pull> {
    let x = |v: u32| Vec3(mesh.positions[v as usize]);
    let [p, q, r] = other.map(x);
    let n = Vec3::unit_normal(p, q, r);
    if n.0 == [0.0; 3] {
        return None;
    }
    let mut far = [(0u32, 0.0f64); 3];
    let mut m = 0;
    for &v in own.iter().filter(|v| !other.contains(v)) {
        far[m] = (v, (x(v) - p).dot(n));
        m += 1;
    }
    let far = &far[..m];
    if far.iter().any(|&(_, d)| d == 0.0 || !d.is_finite()) {
        return None;
    }
    let above = far.iter().filter(|&&(_, d)| d > 0.0).count();
    let (v, d) = match (m, above) {
        // Two far corners on either side: the nearer one crosses.
        (2, 1) => *far
            .iter()
            .min_by(|a, b| a.1.abs().total_cmp(&b.1.abs()))
            .expect("two corners"),
        // Three: the one alone on its side crosses.
        (3, 1) => *far.iter().find(|&&(_, d)| d > 0.0).expect("one above"),
        (3, 2) => *far.iter().find(|&&(_, d)| d < 0.0).expect("one below"),
        _ => return None,
    };
    let len = d.abs() + gap;
    let goal = n.0.map(|c| -d.signum() * c * len);
    Some(Pull {
        a: Corners::vertex(v),
        b: Corners::on_triangle(mesh, other_id, foot(p, q, r, x(v) - n * d)),
        goal,
        path: u32::MAX,
        predicted: false,
    })
}

/// Barycentric weights of `y` (a point in the plane of `p q r`), clamped into the triangle.
fn foot(p: Vec3, q: Vec3, r: Vec3, y: Vec3) -> [f64; 3] {
    let (e1, e2, d) = (q - p, r - p, y - p);
    let (a, b, c) = (e1.dot(e1), e1.dot(e2), e2.dot(e2));
    let (f, g) = (d.dot(e1), d.dot(e2));
    let det = a * c - b * b;
    if det.is_nan() || det <= 0.0 {
        return [1.0 / 3.0; 3];
    }
    let s = ((c * f - b * g) / det).max(0.0);
    let t = ((a * g - b * f) / det).max(0.0);
    let (s, t) = if s + t > 1.0 {
        (s / (s + t), t / (s + t))
    } else {
        (s, t)
    };
    [1.0 - s - t, s, t]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gia::analyze_with_topology;

    #[test]
    fn a_pair_at_a_loop_vertex_is_pulled_across_along_the_normal() {
        let mesh = crate::response::test_meshes::folded_fan();
        let topo = Topology::build(&mesh).unwrap();
        let a = analyze_with_topology(&mesh, &topo).unwrap();
        assert!(
            a.paths.iter().any(|p| !p.loop_vertices.is_empty()),
            "{:?}",
            a.paths.iter().map(|p| p.kind).collect::<Vec<_>>()
        );
        let mut pulls = Vec::new();
        unfold_pulls(&mesh, &topo, &a, 0.1, |_| true, &mut pulls);
        assert!(!pulls.is_empty());
        for p in &pulls {
            // Along a normal of one of the two triangles, by at most half of (distance + gap)
            // each way round, or the whole when one way does not apply.
            let g = Vec3(p.goal);
            assert!(
                g.norm() > 0.1 / 2.0 - 1e-12 && g.norm().is_finite(),
                "{:?}",
                p.goal
            );
            assert_eq!(p.a.n, 1);
            assert_eq!(p.b.n, 3);
            assert!(a.paths.iter().any(|q| q.id as u32 == p.path));
        }
        // Applying the moves frame after frame (each pulled corner by its goal, the other side
        // held) takes the pair apart within a few frames.
        let mut moved = mesh.clone();
        let mut frames = 0;
        loop {
            let now = analyze_with_topology(&moved, &topo).unwrap();
            if now.segments.is_empty() {
                break;
            }
            frames += 1;
            assert!(frames <= 4, "still {} segments", now.segments.len());
            let mut pulls = Vec::new();
            unfold_pulls(&moved, &topo, &now, 0.1, |_| true, &mut pulls);
            assert!(!pulls.is_empty());
            for p in &pulls {
                let v = p.a.v[0] as usize;
                for k in 0..3 {
                    moved.positions[v][k] += p.goal[k];
                }
            }
        }
    }

    #[test]
    fn pairs_of_paths_without_a_loop_vertex_get_nothing() {
        let mesh = crate::response::test_meshes::two_sheets(9, 2.0);
        let topo = Topology::build(&mesh).unwrap();
        let a = analyze_with_topology(&mesh, &topo).unwrap();
        assert!(!a.paths.is_empty());
        assert!(a.paths.iter().all(|p| p.loop_vertices.is_empty()));
        let mut pulls = Vec::new();
        unfold_pulls(&mesh, &topo, &a, 0.1, |_| true, &mut pulls);
        assert!(pulls.is_empty());
    }
}
