//! What the resolve does once the mesh is clean: the polish (further relaxation that keeps it
//! clean), separating exact vertex contacts, and snapping vanishing moves back to the input.

use super::relax::{edge_error, relax};
use super::{ResolveError, Resolver};
use crate::gia::Analyzer;
use crate::mesh::{Mesh, Topology};
use crate::response::Location;

/// A corrected vertex's floor: its unit correction direction, and how far along it the clean
/// mesh has the vertex from its reference point (see [`reference_point`]).
type Floor = (u32, [f64; 3], f64);

impl Resolver<'_> {
    /// Once clean: [`Self::polish_relax`], then [`separate_contacts`] for the vertices the
    /// resolve touched, then [`snap_back`].
    pub(super) fn polish(&mut self) -> Result<(), ResolveError> {
        let s = &self.opts.settings;
        self.polish_relax()?;
        separate_contacts(
            &mut self.cur,
            &self.topo,
            &self.involved,
            s.contact_step * self.mean_edge,
            &mut self.analyzer,
        )?;
        snap_back(
            &mut self.cur,
            &mut self.trial,
            self.input,
            &self.topo,
            s.snap_back * self.mean_edge,
            &mut self.analyzer,
        )
    }

    /// Further relaxation rounds over the region the corrections touched, to bring edge lengths
    /// back toward the input's. Where a round's moves make triangles intersect, those
    /// triangles' vertices stay where they were ([`keep_clean_part`]) and the rest of the round
    /// is kept if its edge-length error is lower; otherwise the step is halved (and doubled
    /// again, up to a full round, after a kept one). [`POLISH_GIVE_UP`] rejected rounds in a
    /// row end the polish.
    ///
    /// The input's edge lengths describe the tangled shape, so plain relaxation pulls corrected
    /// cloth back through. During polishing, every vertex a correction moved is held on the far
    /// side of where the corrections brought it: along its total correction (its position in
    /// the clean mesh minus its input position) it may not come closer to its last target (a
    /// point of the other side's cloth, which moves with that cloth; the input position for a
    /// vertex that never had a target) than the clean mesh has it. It stays free to slide
    /// sideways or go further, and both sheets of a pair may move together.
    fn polish_relax(&mut self) -> Result<(), ResolveError> {
        let mob: Vec<f64> = self
            .mobility
            .iter()
            .zip(&self.ever_moved)
            .map(|(&m, &moved)| if moved { 1.0 } else { m })
            .collect();
        let floors = self.floors();
        let (topo, rest) = (&self.topo, &self.rest[..]);
        let (input, targets) = (self.input, &self.last_target[..]);
        let mut error = edge_error(&self.cur.positions, topo, rest);
        let (mut t, mut rejected) = (1.0f64, 0);
        for _ in 0..self.opts.settings.polish_rounds {
            if rejected == POLISH_GIVE_UP {
                break;
            }
            let trial = &mut self.trial.positions;
            trial.clone_from(&self.cur.positions);
            for _ in 0..self.relax_passes.max(1) {
                relax(trial, topo, rest, &mob, 1);
                for &(v, n, floor) in &floors {
                    let q = reference_point(input, targets, trial, v as usize);
                    let p = &mut trial[v as usize];
                    let along: f64 = (0..3).map(|k| (p[k] - q[k]) * n[k]).sum();
                    if along < floor {
                        for k in 0..3 {
                            p[k] += (floor - along) * n[k];
                        }
                    }
                }
            }
            if t < 1.0 {
                for (p, c) in trial.iter_mut().zip(&self.cur.positions) {
                    for k in 0..3 {
                        p[k] = c[k] + t * (p[k] - c[k]);
                    }
                }
            }
            let clean = keep_clean_part(
                &mut self.trial,
                &self.cur.positions,
                topo,
                &mut self.analyzer,
            )?;
            let e = edge_error(&self.trial.positions, topo, rest);
            if clean && e < error {
                std::mem::swap(&mut self.cur.positions, &mut self.trial.positions);
                error = e;
                t = (2.0 * t).min(1.0);
                rejected = 0;
            } else {
                t *= 0.5;
                rejected += 1;
            }
        }
        Ok(())
    }

    /// The floors of the vertices a correction moved, in the clean mesh.
    fn floors(&self) -> Vec<Floor> {
        let (input, cur) = (self.input, &self.cur);
        (0..cur.vertex_count())
            .filter(|&v| self.ever_moved[v])
            .filter_map(|v| {
                let d = [0, 1, 2].map(|k| cur.positions[v][k] - input.positions[v][k]);
                let len = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
                if !(len > 0.0 && len.is_finite()) {
                    return None;
                }
                let n = d.map(|c| c / len);
                let y = reference_point(input, &self.last_target, &cur.positions, v);
                let floor: f64 = (0..3).map(|k| (cur.positions[v][k] - y[k]) * n[k]).sum();
                Some((v as u32, n, floor))
            })
            .collect()
    }
}

/// Polish rounds rejected in a row (the step halved each time, to 1/64 of a round) after which
/// the polish stops: the relaxation no longer finds anything it may move.
const POLISH_GIVE_UP: u32 = 6;

/// Rounds of [`keep_clean_part`] before it gives up on a trial.
const REVERT_ROUNDS: usize = 8;

/// Makes `trial` clean by putting back, where it intersects, what it moved: every vertex of an
/// intersecting triangle goes back to its position in the clean `cur`, and the analysis runs
/// again, up to [`REVERT_ROUNDS`] times. A pair whose six corners are all back is as in `cur`,
/// so it does not intersect; the moves elsewhere are kept. Returns whether `trial` ends clean.
fn keep_clean_part(
    trial: &mut Mesh,
    cur: &[[f64; 3]],
    topo: &Topology,
    analyzer: &mut Analyzer,
) -> Result<bool, ResolveError> {
    for _ in 0..REVERT_ROUNDS {
        let analysis = analyzer.run(trial, topo)?;
        if analysis.is_clean() {
            return Ok(true);
        }
        let mut changed = false;
        for pair in &analysis.intersecting_pairs {
            for &t in pair {
                for &v in &trial.triangles[t as usize] {
                    let v = v as usize;
                    if trial.positions[v] != cur[v] {
                        trial.positions[v] = cur[v];
                        changed = true;
                    }
                }
            }
        }
        if !changed {
            return Ok(false);
        }
    }
    Ok(analyzer.run(trial, topo)?.is_clean())
}

/// The point a corrected vertex `v`'s floor is measured from, in positions `x`: its last target
/// on the other side (which moves with that cloth), or else its input position.
fn reference_point(
    input: &Mesh,
    last_target: &[Option<Location>],
    x: &[[f64; 3]],
    v: usize,
) -> [f64; 3] {
    match &last_target[v] {
        Some(at) => {
            let tri = input.triangles[at.tri as usize];
            let mut w = [0.0; 3];
            for (c, &b) in tri.iter().zip(&at.bary) {
                for k in 0..3 {
                    w[k] += b * x[*c as usize][k];
                }
            }
            w
        }
        None => input.positions[v],
    }
}

/// Moves apart the vertices in `involved` that sit exactly (bit for bit) on another vertex:
/// each moves `step` along its own area-weighted normal, to the side where the exact analysis
/// still finds the mesh clean (trying `+n`, then `-n`, halving the step up to three times); a
/// vertex for which no trial stays clean is left where it is.
pub(super) fn separate_contacts(
    cur: &mut Mesh,
    topo: &Topology,
    involved: &[bool],
    step: f64,
    analyzer: &mut Analyzer,
) -> Result<(), ResolveError> {
    if !(step > 0.0 && step.is_finite()) {
        return Ok(());
    }
    let key = |p: [f64; 3]| p.map(|c| if c == 0.0 { 0u64 } else { c.to_bits() });
    let mut at: std::collections::HashMap<[u64; 3], Vec<u32>> = Default::default();
    for (v, p) in cur.positions.iter().enumerate() {
        at.entry(key(*p)).or_default().push(v as u32);
    }
    let mut contacts: Vec<u32> = at
        .into_values()
        .filter(|g| g.len() > 1 && g.iter().any(|&v| involved[v as usize]))
        .flatten()
        .collect();
    contacts.sort_unstable();
    for v in contacts {
        let n = vertex_normal(cur, topo, v);
        let p0 = cur.positions[v as usize];
        let mut moved = false;
        let mut h = step;
        for _ in 0..4 {
            for sign in [1.0, -1.0] {
                cur.positions[v as usize] = [0, 1, 2].map(|k| p0[k] + sign * h * n[k]);
                if analyzer.run(cur, topo)?.is_clean() {
                    moved = true;
                    break;
                }
            }
            if moved {
                break;
            }
            h *= 0.5;
        }
        if !moved {
            cur.positions[v as usize] = p0;
        }
    }
    Ok(())
}

/// Puts every vertex coordinate that moved less than `limit` back exactly where it was in
/// `input` (flat cloth the relaxation only slid within its plane stays exactly flat), if the
/// mesh stays clean that way.
pub(super) fn snap_back(
    cur: &mut Mesh,
    trial: &mut Mesh,
    input: &Mesh,
    topo: &Topology,
    limit: f64,
    analyzer: &mut Analyzer,
) -> Result<(), ResolveError> {
    trial.positions.clone_from(&cur.positions);
    let mut changed = false;
    for (p, q) in trial.positions.iter_mut().zip(&input.positions) {
        for k in 0..3 {
            if p[k] != q[k] && (p[k] - q[k]).abs() < limit {
                p[k] = q[k];
                changed = true;
            }
        }
    }
    if changed && analyzer.run(trial, topo)?.is_clean() {
        std::mem::swap(&mut cur.positions, &mut trial.positions);
    }
    Ok(())
}

/// The area-weighted unit normal at vertex `v` (zero if its triangles have no area).
fn vertex_normal(mesh: &Mesh, topo: &Topology, v: u32) -> [f64; 3] {
    let mut n = [0.0f64; 3];
    for &t in topo.vertex_tris(v) {
        let [a, b, c] = mesh.triangle_points(t as usize);
        let (u, w) = (
            [b[0] - a[0], b[1] - a[1], b[2] - a[2]],
            [c[0] - a[0], c[1] - a[1], c[2] - a[2]],
        );
        n[0] += u[1] * w[2] - u[2] * w[1];
        n[1] += u[2] * w[0] - u[0] * w[2];
        n[2] += u[0] * w[1] - u[1] * w[0];
    }
    let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
    if len > 0.0 && len.is_finite() {
        n.map(|c| c / len)
    } else {
        [0.0; 3]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::response::test_meshes::two_sheets;

    #[test]
    fn a_move_that_would_intersect_goes_back_and_the_others_stay() {
        // Sheet A's bump (z = 0.5) under sheet B (z = 1): clean.
        let n = 9;
        let cur = two_sheets(n, 0.5);
        let topo = Topology::build(&cur).unwrap();
        let mut analyzer = Analyzer::default();
        assert!(analyzer.run(&cur, &topo).unwrap().is_clean());
        let centre = (n / 2) * n + n / 2;
        let mut trial = cur.clone();
        trial.positions[centre][2] = 1.5; // through sheet B
        trial.positions[0][0] += 0.01; // a corner of A, far from B's cloth
        trial.positions[n * n][2] += 0.01; // a corner of B, lifted away from A
        assert!(!analyzer.run(&trial, &topo).unwrap().is_clean());
        let clean = keep_clean_part(&mut trial, &cur.positions, &topo, &mut analyzer).unwrap();
        assert!(clean);
        assert!(analyzer.run(&trial, &topo).unwrap().is_clean());
        assert_eq!(trial.positions[centre], cur.positions[centre]);
        assert_ne!(trial.positions[0], cur.positions[0]);
        assert_ne!(trial.positions[n * n], cur.positions[n * n]);
    }
}
