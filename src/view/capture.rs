//! What of a frame the view keeps, copied out on the caller's thread (the daemon's worker or
//! the resolve): the throttle decides, then only what is logged is copied, so the frame's own
//! buffers go back to their owner at once and the writing happens on the view's thread.

use super::Throttle;
use crate::gia::{Analysis, Feature, PathKind};
use crate::mesh::Mesh;
use crate::render::world_view::up_axis;
use crate::serve::FrameOutput;
use std::sync::Arc;

/// One frame as the view logs it.
pub(crate) struct FrameData {
    /// The stream it belongs to (`client_<id>`, `replay`, `resolve`).
    pub stream: Arc<str>,
    pub timeline: &'static str,
    /// Its place on the timeline.
    pub index: i64,
    /// The heavy parts, when the throttle keeps this frame.
    pub world: Option<World>,
    pub plots: Plots,
}

/// The heavy parts of a frame.
pub(crate) struct World {
    pub positions: Vec<[f32; 3]>,
    /// A new mesh generation, on its first logged frame.
    pub generation: Option<Generation>,
    pub paths: Vec<PathStrip>,
    /// Vertices at the paths' loop vertices.
    pub loop_vertices: Vec<u32>,
    /// Inside-region vertices, sorted, each once.
    pub inside: Vec<u32>,
    /// Vertices with a nonzero force, and the force.
    pub forces: Vec<(u32, [f32; 3])>,
    /// Vertices whose correction carries flags.
    pub flagged: Vec<u32>,
}

impl World {
    /// About the bytes it holds (the bound on what may wait for the view's thread).
    pub(crate) fn bytes(&self) -> usize {
        let points: usize = self.paths.iter().map(|p| p.points.len()).sum();
        let generation = self
            .generation
            .as_ref()
            .map_or(0, |g| g.triangles.len() * 12);
        std::mem::size_of::<World>()
            + 12 * (self.positions.len() + points + self.forces.len())
            + 4 * (self.loop_vertices.len()
                + self.inside.len()
                + 2 * self.forces.len()
                + self.flagged.len())
            + generation
    }
}

/// What a new mesh generation brings to the view.
pub(crate) struct Generation {
    pub triangles: Arc<[[u32; 3]]>,
    /// The up axis (0, 1, 2), as the pictures pick it.
    pub up: usize,
    /// The mean edge length (the view's scale for radii and arrows); 1 for a degenerate mesh.
    pub mean_edge: f32,
}

/// One path, as a strip.
pub(crate) struct PathStrip {
    pub kind: PathKind,
    pub id: usize,
    pub partner: usize,
    /// World points; a closed path's first point repeated at its end.
    pub points: Vec<[f32; 3]>,
}

/// The numbers plotted every frame.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Plots {
    pub intersecting_pairs: usize,
    pub paths: [usize; 7],
    pub flagged_vertices: Option<u32>,
    pub analysis_ms: f64,
    pub response_ms: Option<f64>,
    /// Frames whose heavy parts the view had to drop since the last plotted frame (it was
    /// behind; the daemon never waits for it).
    pub dropped: u64,
}

/// One stream's throttle state on the caller's side.
pub(crate) struct Capture {
    pub stream: Arc<str>,
    timeline: &'static str,
    throttle: Throttle,
    /// Frames captured so far.
    count: u64,
    /// The next whole frame starts a mesh generation.
    fresh: bool,
    last_had_paths: bool,
}

impl Capture {
    pub(crate) fn new(stream: &str, timeline: &'static str, throttle: Throttle) -> Self {
        Capture {
            stream: stream.into(),
            timeline,
            throttle,
            count: 0,
            fresh: true,
            last_had_paths: false,
        }
    }

    /// The capture of the daemon's client `client`.
    pub(crate) fn for_client(&self, client: u32) -> Self {
        Capture::new(
            &format!("client_{client:08x}"),
            self.timeline,
            self.throttle,
        )
    }

    /// A new mesh generation: its first frame is logged whole, with the triangles, whatever
    /// the throttle says (the view then shows the new cloth, not the last one's).
    pub(crate) fn new_generation(&mut self) {
        self.fresh = true;
    }

    /// The heavy parts of the last frame taken were dropped (the view was behind): the next
    /// frame is logged whole, with the triangles if those were among them.
    pub(crate) fn world_dropped(&mut self, had_generation: bool) {
        self.fresh |= had_generation;
        // (So the next frame is logged whole and replaces what the view still shows.)
        self.last_had_paths = true;
    }

    /// What of frame `index` the view logs: `positions` as sent (x, y, z per vertex) of `mesh`,
    /// its `analysis` and, from the daemon, its `output`.
    pub(crate) fn take(
        &mut self,
        index: i64,
        positions: &[f32],
        mesh: &Mesh,
        analysis: &Analysis,
        output: Option<&FrameOutput>,
    ) -> FrameData {
        let has_paths = !analysis.paths.is_empty();
        let whole = self.fresh
            || self
                .throttle
                .logs(self.count, has_paths, self.last_had_paths);
        self.count += 1;
        let world = whole.then(|| {
            self.last_had_paths = has_paths;
            let generation = std::mem::take(&mut self.fresh).then(|| {
                let m = mesh.mean_edge_length() as f32;
                Generation {
                    triangles: Arc::from(mesh.triangles.as_slice()),
                    up: up_axis(mesh),
                    mean_edge: if m.is_finite() && m > 0.0 { m } else { 1.0 },
                }
            });
            world(positions, generation, analysis, output)
        });
        let mut counts = [0; 7];
        for (c, n) in counts.iter_mut().zip(analysis.kind_counts()) {
            *c = n;
        }
        let t = &analysis.timings;
        let plots = match output {
            Some(out) => Plots {
                intersecting_pairs: analysis.intersecting_pairs.len(),
                paths: counts,
                flagged_vertices: Some(out.flagged_vertices),
                analysis_ms: f64::from(out.timings.analysis_total - out.timings.response),
                response_ms: Some(f64::from(out.timings.response)),
                dropped: 0,
            },
            None => Plots {
                intersecting_pairs: analysis.intersecting_pairs.len(),
                paths: counts,
                flagged_vertices: None,
                analysis_ms: t.broad + t.narrow + t.paths + t.regions,
                response_ms: None,
                dropped: 0,
            },
        };
        FrameData {
            stream: self.stream.clone(),
            timeline: self.timeline,
            index,
            world,
            plots,
        }
    }
}

fn world(
    positions: &[f32],
    generation: Option<Generation>,
    analysis: &Analysis,
    output: Option<&FrameOutput>,
) -> World {
    let mut inside: Vec<u32> = analysis
        .paths
        .iter()
        .flat_map(|p| p.inside_vertices.iter().copied())
        .collect();
    inside.sort_unstable();
    inside.dedup();
    let paths = analysis
        .paths
        .iter()
        .map(|p| {
            let mut points: Vec<[f32; 3]> =
                p.points.iter().map(|q| q.world.map(|x| x as f32)).collect();
            if p.closed {
                if let Some(&first) = points.first() {
                    points.push(first);
                }
            }
            PathStrip {
                kind: p.kind,
                id: p.id,
                partner: p.partner,
                points,
            }
        })
        .collect();
    let loop_vertices = analysis
        .paths
        .iter()
        .flat_map(|p| p.points.iter())
        .filter_map(|q| match q.feature {
            Feature::Vertex(v) => Some(v),
            _ => None,
        })
        .collect();
    let corrections = output.map_or(&[][..], |o| o.corrections.as_slice());
    World {
        positions: positions
            .chunks_exact(3)
            .map(|p| [p[0], p[1], p[2]])
            .collect(),
        generation,
        paths,
        loop_vertices,
        inside,
        forces: corrections
            .iter()
            .filter(|c| c.value.force.iter().any(|&x| x != 0.0))
            .map(|c| (c.vertex, c.value.force))
            .collect(),
        flagged: corrections
            .iter()
            .filter(|c| c.value.flags != 0)
            .map(|c| c.vertex)
            .collect(),
    }
}
