//! What one frame (or one resolve iteration) logs, entity by entity, on the view's thread. A
//! stream `S` (a daemon's client `client_<id>`, `replay` or `resolve`) logs, at its frame's
//! index on its timeline:
//!
//! - `world/S/cloth`: the mesh (its triangles once a generation, then positions and normals),
//!   inside-region vertices in the pictures' inside shade, see-through;
//! - `world/S/paths`: every path as a line strip in its kind's colour (closed ones closed),
//!   labelled with its kind, index and partner (shown on hover);
//! - `world/S/loop_vertices`, `world/S/inside`: points;
//! - `world/S/forces`: each correction's force as an arrow from its vertex, scaled so the
//!   longest is one and a half mean edge lengths (the scale is the plot `force_arrow_scale`);
//! - `world/S/flagged`: the vertices whose correction carries flags (CCD off, settling);
//! - `plots/S/...`: intersecting pairs, paths by kind, flagged vertices, analysis and response
//!   milliseconds, the arrow scale, frames the view dropped: every frame whatever the throttle.
//!
//! A frame without heavy parts logs none: the viewer shows the last logged ones.

use super::capture::{FrameData, Plots, World};
use crate::gia::PathKind;
use crate::render::{kind_color, INSIDE_COLOR, LOOP_COLOR};
use rerun::{
    Arrows3D, Color, LineStrips3D, Mesh3D, Points3D, Radius, RecordingStream, Scalars, SeriesLines,
    ViewCoordinates,
};
use std::sync::Arc;

/// The cloth's colour outside the inside regions (as in the pictures).
const CLOTH_COLOR: [u8; 3] = [200, 210, 225];
/// Flagged vertices' colour.
const FLAGGED_COLOR: [u8; 3] = [235, 40, 150];
/// Force arrows' colour.
const FORCE_COLOR: [u8; 3] = [40, 40, 40];
/// The cloth's opacity (of 255).
const CLOTH_ALPHA: u8 = 170;
/// The longest force arrow, in mean edge lengths.
const ARROW_EDGES: f32 = 1.5;

/// One stream's state on the view's thread.
pub(crate) struct Stream {
    name: Arc<str>,
    triangles: Arc<[[u32; 3]]>,
    mean_edge: f32,
    /// The plots' styles are logged.
    styled: bool,
    warned: bool,
    normals: Vec<[f32; 3]>,
    inside: Vec<bool>,
}

impl Stream {
    pub(crate) fn new(name: Arc<str>) -> Self {
        Stream {
            name,
            triangles: Arc::from(Vec::new()),
            mean_edge: 1.0,
            styled: false,
            warned: false,
            normals: Vec::new(),
            inside: Vec::new(),
        }
    }

    /// Logs `f`; a failure to log is reported once and never stops the caller.
    pub(crate) fn log(&mut self, rec: &RecordingStream, f: &FrameData) {
        if let Err(e) = self.try_log(rec, f) {
            if !self.warned {
                tracing::warn!(stream = &*self.name, "the Rerun view could not log: {e}");
                self.warned = true;
            }
        }
    }

    fn try_log(
        &mut self,
        rec: &RecordingStream,
        f: &FrameData,
    ) -> rerun::RecordingStreamResult<()> {
        if !self.styled {
            // The path plots in the kinds' colours.
            for kind in PathKind::ALL {
                rec.log_static(
                    format!("plots/{}/paths/{}", self.name, kind.name()),
                    &SeriesLines::new()
                        .with_colors([rgb(kind_color(kind))])
                        .with_names([kind.name()]),
                )?;
            }
            self.styled = true;
        }
        rec.set_time_sequence(f.timeline, f.index);
        let scale = match &f.world {
            Some(w) => self.log_world(rec, w)?,
            None => None,
        };
        self.log_plots(rec, &f.plots, scale)
    }

    /// The heavy parts; returns the force arrows' scale when there were forces.
    fn log_world(
        &mut self,
        rec: &RecordingStream,
        w: &World,
    ) -> rerun::RecordingStreamResult<Option<f32>> {
        let world = format!("world/{}", self.name);
        let p = &w.positions;
        let at = |v: u32| p.get(v as usize).copied().unwrap_or([0.0; 3]);
        self.inside.clear();
        self.inside.resize(p.len(), false);
        for &v in &w.inside {
            if let Some(x) = self.inside.get_mut(v as usize) {
                *x = true;
            }
        }
        let colors = self
            .inside
            .iter()
            .map(|&i| rgb(if i { INSIDE_COLOR } else { CLOTH_COLOR }));
        if let Some(g) = &w.generation {
            let triangles = &g.triangles;
            self.triangles = triangles.clone();
            self.mean_edge = g.mean_edge;
            vertex_normals(p, triangles, &mut self.normals);
            // Garments stand on y, flat or draped cloth on z, as in the pictures.
            let up = match g.up {
                1 => ViewCoordinates::RIGHT_HAND_Y_UP(),
                _ => ViewCoordinates::RIGHT_HAND_Z_UP(),
            };
            rec.log_static("world", &up)?;
            rec.log(
                format!("{world}/cloth"),
                &Mesh3D::new(p.iter().copied())
                    .with_triangle_indices(triangles.iter().copied())
                    .with_vertex_normals(self.normals.iter().copied())
                    .with_vertex_colors(colors)
                    // See-through, so the paths between layers show.
                    .with_albedo_factor(rerun::datatypes::Rgba32::from_unmultiplied_rgba(
                        255,
                        255,
                        255,
                        CLOTH_ALPHA,
                    )),
            )?;
        } else {
            vertex_normals(p, &self.triangles, &mut self.normals);
            rec.log(
                format!("{world}/cloth"),
                &Mesh3D::update_fields()
                    .with_vertex_positions(p.iter().copied())
                    .with_vertex_normals(self.normals.iter().copied())
                    .with_vertex_colors(colors),
            )?;
        }
        // Paths thick enough to show through the cloth on both sides.
        let radius = Radius::new_scene_units(0.2 * self.mean_edge);
        let dot = Radius::new_scene_units(0.25 * self.mean_edge);
        let small = Radius::new_scene_units(0.1 * self.mean_edge);
        let thin = Radius::new_scene_units(0.05 * self.mean_edge);
        rec.log(
            format!("{world}/paths"),
            &LineStrips3D::new(w.paths.iter().map(|s| s.points.iter().copied()))
                .with_colors(w.paths.iter().map(|s| rgb(kind_color(s.kind))))
                .with_labels(
                    w.paths
                        .iter()
                        .map(|s| format!("{} {} (partner {})", s.kind.name(), s.id, s.partner)),
                )
                // (Shown on hover: a tangle's labels would hide it.)
                .with_show_labels(false)
                .with_radii([radius]),
        )?;
        rec.log(
            format!("{world}/loop_vertices"),
            &Points3D::new(w.loop_vertices.iter().map(|&v| at(v)))
                .with_colors([rgb(LOOP_COLOR)])
                .with_radii([dot]),
        )?;
        rec.log(
            format!("{world}/inside"),
            &Points3D::new(w.inside.iter().map(|&v| at(v)))
                .with_colors([rgb(INSIDE_COLOR)])
                .with_radii([thin]),
        )?;
        let longest = w
            .forces
            .iter()
            .map(|(_, f)| norm(*f))
            .fold(0.0f32, f32::max);
        let scale = if longest > 0.0 && longest.is_finite() {
            ARROW_EDGES * self.mean_edge / longest
        } else {
            0.0
        };
        rec.log(
            format!("{world}/forces"),
            &Arrows3D::from_vectors(w.forces.iter().map(|(_, f)| f.map(|x| x * scale)))
                .with_origins(w.forces.iter().map(|&(v, _)| at(v)))
                .with_colors([rgb(FORCE_COLOR)])
                .with_radii([thin]),
        )?;
        rec.log(
            format!("{world}/flagged"),
            &Points3D::new(w.flagged.iter().map(|&v| at(v)))
                .with_colors([rgb(FLAGGED_COLOR)])
                .with_radii([small]),
        )?;
        Ok((scale > 0.0).then_some(scale))
    }

    /// The plots, every frame.
    fn log_plots(
        &self,
        rec: &RecordingStream,
        p: &Plots,
        scale: Option<f32>,
    ) -> rerun::RecordingStreamResult<()> {
        let plots = format!("plots/{}", self.name);
        let scalar = |name: &str, x: f64| rec.log(format!("{plots}/{name}"), &Scalars::single(x));
        scalar("intersecting_pairs", p.intersecting_pairs as f64)?;
        for (kind, n) in PathKind::ALL.iter().zip(p.paths) {
            scalar(&format!("paths/{}", kind.name()), n as f64)?;
        }
        if let Some(n) = p.flagged_vertices {
            scalar("flagged_vertices", f64::from(n))?;
        }
        scalar("ms/analysis", p.analysis_ms)?;
        if let Some(ms) = p.response_ms {
            scalar("ms/response", ms)?;
        }
        if let Some(s) = scale {
            scalar("force_arrow_scale", f64::from(s))?;
        }
        scalar("view_dropped_frames", p.dropped as f64)?;
        Ok(())
    }
}

fn rgb(c: [u8; 3]) -> Color {
    Color::from_rgb(c[0], c[1], c[2])
}

fn norm(v: [f32; 3]) -> f32 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

fn sub(a: [f32; 3], b: [f32; 3]) -> [f32; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

/// Area-weighted vertex normals of `triangles` into `out` (zero where a vertex has no area).
fn vertex_normals(p: &[[f32; 3]], triangles: &[[u32; 3]], out: &mut Vec<[f32; 3]>) {
    out.clear();
    out.resize(p.len(), [0.0; 3]);
    for t in triangles {
        let [Some(a), Some(b), Some(c)] = t.map(|v| p.get(v as usize)) else {
            continue;
        };
        let (e1, e2) = (sub(*b, *a), sub(*c, *a));
        let n = [
            e1[1] * e2[2] - e1[2] * e2[1],
            e1[2] * e2[0] - e1[0] * e2[2],
            e1[0] * e2[1] - e1[1] * e2[0],
        ];
        for &v in t {
            let o = &mut out[v as usize];
            for k in 0..3 {
                o[k] += n[k];
            }
        }
    }
    for n in out.iter_mut() {
        let l = norm(*n);
        *n = if l > 0.0 && l.is_finite() {
            n.map(|x| x / l)
        } else {
            [0.0; 3]
        };
    }
}
