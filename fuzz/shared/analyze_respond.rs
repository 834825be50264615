//! Shared by the `analyze_respond` fuzz target (`fuzz/fuzz_targets/analyze_respond.rs`) and the
//! proptest `tests/it/analysis_response_no_panic.rs` (which includes this file with `#[path]`):
//! a small mesh built from arbitrary bytes, and the whole analysis + response run on it with
//! the invariants a user relies on checked.
//!
//! Every triangle pair is also tested on its own with `intersect_triangles`, so a pair the
//! broad phase or a shortcut missed shows up as a difference.
//!
//! The meshes are small and live on a small integer grid, so coplanar triangles, shared
//! vertices, touching edges and other degenerate contacts are common (the cases exact
//! predicates with symbolic perturbation exist for). Two shapes:
//! - *sheets*: one or two `w × h` grid sheets (uv = grid coordinates, always a valid
//!   parameterization), some cells dropped, each cell's diagonal chosen, every vertex moved on
//!   the integer grid: always valid topology, often self-intersecting.
//! - *soup*: a few vertices on a 4 × 4 × 4 grid and triangles with arbitrary indices and
//!   arbitrary per-corner uvs: mostly rejected by validation, which must then say why.

use untangle_engine::gia::{
    intersect_triangles, Analysis, Analyzer, GiaError, PathKind, Segment, Timings,
};
use untangle_engine::mesh::{validate, Mesh, Topology};
use untangle_engine::response::{
    respond, Masses, Physics, Responder, ResponseSettings, SelfContact, BOUNDARY_PUSH, INSIDE,
    NEAR_PATH, SETTLING,
};

/// Reads bytes one at a time; zeros once the input is exhausted.
pub struct ByteReader<'a> {
    data: &'a [u8],
    pos: usize,
}

impl<'a> ByteReader<'a> {
    pub fn new(data: &'a [u8]) -> Self {
        ByteReader { data, pos: 0 }
    }

    pub fn byte(&mut self) -> u8 {
        let b = self.data.get(self.pos).copied().unwrap_or(0);
        self.pos += 1;
        b
    }

    /// A value in `0..n` (`n > 0`).
    pub fn below(&mut self, n: u32) -> u32 {
        u32::from(self.byte()) % n
    }

    /// A grid coordinate in `-r..=r`, as a float.
    pub fn grid(&mut self, r: i32) -> f64 {
        f64::from(self.below((2 * r + 1) as u32) as i32 - r)
    }
}

/// A small mesh (at most 32 vertices and 36 triangles) from `data`; see the module docs.
pub fn mesh_from_bytes(r: &mut ByteReader) -> Mesh {
    let mode = r.byte();
    if mode & 1 == 0 {
        sheets(r, mode)
    } else {
        soup(r)
    }
}

fn sheets(r: &mut ByteReader, mode: u8) -> Mesh {
    let w = 2 + r.below(3);
    let h = 2 + r.below(3);
    let count = if mode & 2 == 0 { 1 } else { 2 };
    let mut m = Mesh::default();
    for s in 0..count {
        let base = m.positions.len() as u32;
        for j in 0..h {
            for i in 0..w {
                // The sheet's own grid, lifted by `s` and moved by -1..=1 (x, y) and -2..=2 (z).
                let (x, y, z) = (r.grid(1), r.grid(1), r.grid(2));
                m.positions
                    .push([f64::from(i) + x, f64::from(j) + y, f64::from(s) + z]);
                m.uvs.push([f64::from(i), f64::from(j)]);
            }
        }
        for j in 0..h - 1 {
            for i in 0..w - 1 {
                let c = r.byte();
                if c.is_multiple_of(8) {
                    continue; // a dropped cell: a hole or a notch in the boundary
                }
                let v = |a: u32, b: u32| base + b * w + a;
                let (p00, p10, p01, p11) = (v(i, j), v(i + 1, j), v(i, j + 1), v(i + 1, j + 1));
                let tris = if c & 8 == 0 {
                    [[p00, p10, p11], [p00, p11, p01]]
                } else {
                    [[p00, p10, p01], [p10, p11, p01]]
                };
                m.triangles.extend_from_slice(&tris);
            }
        }
    }
    m.tri_uvs = m.triangles.clone();
    m
}

fn soup(r: &mut ByteReader) -> Mesh {
    let nv = 3 + r.below(10);
    let nt = 1 + r.below(12);
    let nuv = 1 + r.below(8);
    let mut m = Mesh::default();
    for _ in 0..nv {
        let p = [r.below(4), r.below(4), r.below(4)];
        m.positions.push(p.map(f64::from));
    }
    for _ in 0..nuv {
        m.uvs.push([f64::from(r.below(4)), f64::from(r.below(4))]);
    }
    for _ in 0..nt {
        m.triangles.push([r.below(nv), r.below(nv), r.below(nv)]);
        m.tri_uvs.push([r.below(nuv), r.below(nuv), r.below(nuv)]);
    }
    m
}

/// A second frame of `mesh`: a few vertices moved on the grid (the rest bitwise unchanged, so
/// the incremental analysis reuses their pairs).
pub fn next_frame(r: &mut ByteReader, mesh: &Mesh) -> Mesh {
    let mut m = mesh.clone();
    let moves = r.below(4);
    for _ in 0..moves {
        let v = r.below(m.positions.len() as u32) as usize;
        let d = [r.grid(1), r.grid(1), r.grid(1)];
        for (p, d) in m.positions[v].iter_mut().zip(d) {
            *p += d;
        }
    }
    m
}

/// What one run did (for a fuzzer's statistics or a proptest's coverage check).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Outcome {
    /// The mesh passed validation and its topology built.
    pub valid: bool,
    /// Intersecting triangle pairs of the first frame.
    pub pairs: usize,
    /// Paths of the first frame.
    pub paths: usize,
}

/// Builds a mesh from `data`, validates it, and runs the analysis and the response on it (and on
/// a second frame, incrementally and from scratch). Returns what happened, or the invariant that
/// was broken (the fuzz target panics with it, the proptest fails with it). Never panics itself;
/// a panic comes from the library.
pub fn run(data: &[u8]) -> Result<Outcome, String> {
    let mut r = ByteReader::new(data);
    let mesh = mesh_from_bytes(&mut r);
    let Some(topo) = validated(&mesh) else {
        return Ok(Outcome::default());
    };
    let settings = ResponseSettings::default();
    let mut analyzer = Analyzer::default();
    let a = analyzer
        .run(&mesh, &topo)
        .map_err(|e| format!("analysis of a valid mesh failed: {e}"))?;
    check_analysis(&mesh, &topo, &a)?;
    let mut responder = Responder::default();
    let resp = responder
        .run(&mesh, &topo, &a, &settings)
        .map_err(|e| format!("response to its own analysis failed: {e}"))?
        .clone();
    check_response(&mesh, &resp)?;
    // The same frame in physical units, with masses (some pinned) and a time step read from the
    // input: the step bound and momentum must hold whatever they are.
    let physics = physics_from_bytes(&mut r, mesh.vertex_count());
    let phys = Responder::default()
        .run_with(&mesh, &topo, &a, &settings, &physics)
        .map_err(|e| format!("physical response failed: {e}"))?
        .clone();
    check_physical(&mesh, &topo, &phys, &physics, &settings)?;
    let outcome = Outcome {
        valid: true,
        pairs: a.intersecting_pairs.len(),
        paths: a.paths.len(),
    };

    // A second frame: the incremental analysis must equal a fresh one, and the reused
    // responder must give what a fresh one gives.
    let moved = next_frame(&mut r, &mesh);
    if validate(&moved).is_err() {
        return Ok(outcome);
    }
    let inc = analyzer.run(&moved, &topo);
    let full = Analyzer::default().run_full(&moved, &topo);
    let (inc, full) = match (inc, full) {
        (Ok(i), Ok(f)) => (i, f),
        (Err(GiaError::Unmatched(f)), _) | (_, Err(GiaError::Unmatched(f))) => {
            return Err(format!("second frame: unmatched end point {f:?}"))
        }
        (i, f) => return Err(format!("second frame: {:?} vs {:?}", i.err(), f.err())),
    };
    if !same_analysis(&inc, &full) {
        return Err(format!(
            "incremental analysis differs from a fresh one: {} vs {} pairs, {} vs {} paths",
            inc.intersecting_pairs.len(),
            full.intersecting_pairs.len(),
            inc.paths.len(),
            full.paths.len()
        ));
    }
    check_analysis(&moved, &topo, &full)?;
    wire_frames_match(&mesh, &moved, &topo, &full)?;
    let reused = responder
        .run(&moved, &topo, &full, &settings)
        .map_err(|e| format!("second frame's response failed: {e}"))?
        .clone();
    let fresh = respond(&moved, &topo, &full, &settings)
        .map_err(|e| format!("fresh response failed: {e}"))?;
    check_response(&moved, &fresh)?;
    if reused.forces != fresh.forces
        || reused.flags != fresh.flags
        || reused.displacements != fresh.displacements
    {
        return Err("a reused responder differs from a fresh one on the second frame".into());
    }
    Ok(outcome)
}

/// The daemon's path: both frames loaded as f32 (`Analyzer::load`, the positions are
/// small integers, exact in f32) into one mesh buffer, as the daemon does, must give the fresh
/// analysis of the second frame.
fn wire_frames_match(
    first: &Mesh,
    second: &Mesh,
    topo: &Topology,
    full: &Analysis,
) -> Result<(), String> {
    let wire = |m: &Mesh| -> Vec<f32> {
        m.positions
            .iter()
            .flat_map(|p| p.map(|x| x as f32))
            .collect()
    };
    let mut analyzer = Analyzer::default();
    let mut held = first.clone();
    for (k, m) in [first, second].into_iter().enumerate() {
        let frame = analyzer
            .load(&wire(m), &mut held, k == 1)
            .map_err(|e| format!("loading valid frame {k} failed: {e}"))?;
        if held.positions != m.positions {
            return Err(format!("frame {k} loaded other positions"));
        }
        let a = analyzer
            .run_loaded(frame, &held, topo)
            .map_err(|e| format!("loaded frame {k}: {e}"))?;
        if k == 1 && !same_analysis(a, full) {
            return Err("a loaded frame's analysis differs from a fresh one".into());
        }
    }
    Ok(())
}

fn validated(mesh: &Mesh) -> Option<Topology> {
    validate(mesh).ok()?;
    Topology::build(mesh).ok()
}

fn same_analysis(a: &Analysis, b: &Analysis) -> bool {
    let strip = |x: &Analysis| Analysis {
        timings: Timings::default(),
        ..x.clone()
    };
    strip(a) == strip(b)
}

/// The analysis' documented structure: pairs ordered, distinct, the segments' pairs, never two
/// triangles sharing an edge; paths indexed by id with mutual partners, every index in range.
pub fn check_analysis(mesh: &Mesh, topo: &Topology, a: &Analysis) -> Result<(), String> {
    let (nv, nt) = (mesh.vertex_count(), mesh.triangle_count());
    if a.vertices != nv || a.triangles != nt {
        return Err(format!(
            "analysis counts {} vertices, {} triangles; mesh has {nv}, {nt}",
            a.vertices, a.triangles
        ));
    }
    if a.components != topo.component_count {
        return Err(format!(
            "analysis counts {} components, topology {}",
            a.components, topo.component_count
        ));
    }
    for w in a.intersecting_pairs.windows(2) {
        if w[0] >= w[1] {
            return Err(format!(
                "pairs not sorted and distinct: {:?}, {:?}",
                w[0], w[1]
            ));
        }
    }
    let mut seg_pairs: Vec<[u32; 2]> = a.segments.iter().map(|s| s.tris).collect();
    seg_pairs.sort_unstable();
    seg_pairs.dedup();
    if seg_pairs != a.intersecting_pairs {
        return Err("intersecting pairs are not the segments' pairs".into());
    }
    for &[p, q] in &a.intersecting_pairs {
        if p >= q || q as usize >= nt {
            return Err(format!(
                "pair [{p}, {q}]: not two distinct triangles in range"
            ));
        }
        let (tp, tq) = (mesh.triangles[p as usize], mesh.triangles[q as usize]);
        if tp.iter().filter(|v| tq.contains(v)).count() >= 2 {
            return Err(format!("pair [{p}, {q}] shares an edge"));
        }
    }
    for s in &a.segments {
        if s.points.iter().flatten().any(|x| !x.is_finite()) {
            return Err(format!("segment {:?}: non-finite point", s.tris));
        }
    }
    // Every triangle pair, tested on its own (no broad phase, no flat-fan shortcut): it
    // intersects iff the analysis lists it, the test is symmetric, and the analysis' segment
    // is the pair's segment (the broad phase misses nothing).
    let ends = |s: &Segment| {
        let mut e = s.ends;
        e.sort();
        e
    };
    for p in 0..nt as u32 {
        for q in p + 1..nt as u32 {
            let pq = intersect_triangles(mesh, topo, p, q);
            let qp = intersect_triangles(mesh, topo, q, p);
            if pq.as_ref().map(|s| (s.tris, ends(s))) != qp.as_ref().map(|s| (s.tris, ends(s))) {
                return Err(format!(
                    "intersect_triangles({p}, {q}) is not symmetric: {pq:?} vs {qp:?}"
                ));
            }
            let listed = a.intersecting_pairs.binary_search(&[p, q]).is_ok();
            match pq {
                Some(s) if !listed => {
                    return Err(format!(
                        "pair [{p}, {q}] intersects ({s:?}) but is not listed"
                    ))
                }
                None if listed => {
                    return Err(format!("pair [{p}, {q}] is listed but does not intersect"))
                }
                Some(s) => {
                    if s.tris != [p, q] {
                        return Err(format!("pair [{p}, {q}]: segment of {:?}", s.tris));
                    }
                    let found = a.segments.iter().filter(|t| t.tris == [p, q]).count();
                    if found != 1
                        || !a
                            .segments
                            .iter()
                            .any(|t| t.tris == [p, q] && ends(t) == ends(&s))
                    {
                        return Err(format!("pair [{p}, {q}]: {found} segments in the analysis, none with the pair's own ends {:?}", s.ends));
                    }
                }
                None => {}
            }
        }
    }
    for (i, p) in a.paths.iter().enumerate() {
        if p.id != i {
            return Err(format!("path {i} has id {}", p.id));
        }
        let Some(q) = a.paths.get(p.partner) else {
            return Err(format!("path {i}: partner {} out of range", p.partner));
        };
        if q.partner != i {
            return Err(format!(
                "path {i}: partner {} has partner {}",
                p.partner, q.partner
            ));
        }
        if p.partner_point.len() != p.points.len() {
            return Err(format!("path {i}: partner_point length"));
        }
        if p.partner_point
            .iter()
            .any(|&k| k as usize >= q.points.len())
        {
            return Err(format!("path {i}: partner point out of range"));
        }
        if p.segments.iter().any(|&s| s as usize >= a.segments.len())
            || p.segment_tris.iter().any(|&t| t as usize >= nt)
            || p.points.iter().any(|pt| pt.tri as usize >= nt)
        {
            return Err(format!("path {i}: segment or triangle index out of range"));
        }
        if p.inside_vertices.windows(2).any(|w| w[0] >= w[1])
            || p.inside_vertices.iter().any(|&v| v as usize >= nv)
        {
            return Err(format!(
                "path {i}: inside vertices not sorted, distinct, in range"
            ));
        }
        let closed_kind = matches!(p.kind, PathKind::Closed | PathKind::LL);
        if closed_kind && p.boundary_ends != 0 || p.boundary_ends > 2 {
            return Err(format!(
                "path {i} ({:?}) has {} boundary ends",
                p.kind, p.boundary_ends
            ));
        }
    }
    Ok(())
}

/// Masses (uniform or per vertex, a few pinned) and a time step from the input.
fn physics_from_bytes(r: &mut ByteReader, nv: usize) -> Physics {
    let dt = [5e-4, 2e-3, 1.0 / 120.0, 8e-3][(r.byte() % 4) as usize];
    let scale = [1e-4, 1e-3, 1e-2, 1.0][(r.byte() % 4) as usize];
    let masses = if r.byte().is_multiple_of(2) {
        Masses::Uniform(scale)
    } else {
        let mut m: Vec<f64> = (0..nv)
            .map(|_| match r.byte() % 8 {
                0 => 0.0,
                k => scale * k as f64,
            })
            .collect();
        if m.iter().all(|&x| x == 0.0) {
            m[0] = scale;
        }
        Masses::PerVertex(m)
    };
    let self_contact = if r.byte().is_multiple_of(2) {
        SelfContact::Simulator
    } else {
        SelfContact::Daemon
    };
    Physics {
        masses,
        dt,
        thickness: 0.0,
        self_contact,
    }
}

/// Physical units: everything finite, no vertex moves more than the step bound of its local
/// edge length, pinned vertices not at all, and without pinned vertices momentum (and so the
/// forces) sums to zero. (A pinned vertex is kinematic: the share of a pull it would have taken
/// is nobody's, so with pinned vertices the free ones' momentum need not sum to zero.)
fn check_physical(
    mesh: &Mesh,
    topo: &Topology,
    resp: &untangle_engine::response::Response,
    physics: &Physics,
    settings: &ResponseSettings,
) -> Result<(), String> {
    if !resp.physical {
        return Err("masses and a time step were given, but the response is not physical".into());
    }
    let finite = |x: &[[f32; 3]]| x.iter().flatten().all(|c| c.is_finite());
    if !finite(&resp.forces) || !finite(&resp.velocities) || !finite(&resp.displacements) {
        return Err("non-finite physical correction".into());
    }
    let pinned = (0..mesh.vertex_count()).any(|v| physics.mass(v) == 0.0);
    let mut p = [0.0f64; 3];
    let mut scale = 0.0f64;
    for v in 0..mesh.vertex_count() {
        let d = resp.displacements[v].map(f64::from);
        let len = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
        let edges = topo.vertex_edges(v as u32);
        let h = edges
            .iter()
            .map(|&e| {
                let [a, b] = topo.edges[e as usize];
                let (x, y) = (mesh.positions[a as usize], mesh.positions[b as usize]);
                ((x[0] - y[0]).powi(2) + (x[1] - y[1]).powi(2) + (x[2] - y[2]).powi(2)).sqrt()
            })
            .sum::<f64>()
            / edges.len().max(1) as f64;
        if len > settings.step_limit(physics.dt) * h * (1.0 + 1e-6) {
            return Err(format!(
                "vertex {v} moves {len}, more than the step bound of {} x {h}",
                settings.step_limit(physics.dt)
            ));
        }
        let m = physics.mass(v);
        if m == 0.0 && len != 0.0 {
            return Err(format!("pinned vertex {v} moves {len}"));
        }
        for (pk, &vk) in p.iter_mut().zip(&resp.velocities[v]) {
            let mv = m * f64::from(vk);
            *pk += mv;
            scale += mv.abs();
        }
    }
    if !pinned && p.iter().any(|x| x.abs() > 1e-5 * scale + 1e-12) {
        return Err(format!("momentum {p:?} (total {scale}) is not zero"));
    }
    Ok(())
}

/// The response's promises: one entry per vertex, everything finite, forces summing to zero
/// (momentum), flags only the documented bits.
pub fn check_response(
    mesh: &Mesh,
    resp: &untangle_engine::response::Response,
) -> Result<(), String> {
    let nv = mesh.vertex_count();
    if resp.forces.len() != nv || resp.displacements.len() != nv || resp.flags.len() != nv {
        return Err("response vectors do not have one entry per vertex".into());
    }
    let mut sum = [0.0f64; 3];
    let mut scale = 0.0f64;
    for f in &resp.forces {
        for k in 0..3 {
            if !f[k].is_finite() {
                return Err(format!("non-finite force {f:?}"));
            }
            sum[k] += f64::from(f[k]);
            scale += f64::from(f[k].abs());
        }
    }
    // Forces are accumulated in f64 and rounded to f32 per vertex: the sum is zero up to that
    // rounding (relative 2^-24 per entry).
    if sum.iter().any(|s| s.abs() > 1e-6 * scale + 1e-9) {
        return Err(format!(
            "forces do not sum to zero: {sum:?} (total magnitude {scale})"
        ));
    }
    if resp.displacements.iter().flatten().any(|x| !x.is_finite()) {
        return Err("non-finite displacement".into());
    }
    let known = INSIDE | NEAR_PATH | BOUNDARY_PUSH | SETTLING;
    if let Some(f) = resp.flags.iter().find(|&&f| f & !known != 0) {
        return Err(format!("undocumented flag bits {f:#x}"));
    }
    Ok(())
}
