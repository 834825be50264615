//! Pictures of an analysis, like the paper's Figures 1 and 2 (`untangle render`): the
//! parameter domain with its triangles, each path in its kind's colour, loop vertices marked,
//! inside regions shaded, a legend; and a world view (orthographic) of the same.
//!
//! - `uv_view`: the parameter domain, one cloth piece beside the next.
//! - `world_view`: an orthographic view, triangles painted back to front.
//! - `legend`: the colour swatches with the kinds' names and counts, under the panels
//!   (as many rows as the width needs; [`legend_height`]).
//! - `font`: the tiny built-in bitmap font the legend is written in.
//!
//! Drawing is tiny-skia's (anti-aliased paths, fills and strokes).

mod font;
pub(crate) mod legend;
pub(crate) mod uv_view;
pub(crate) mod world_view;

pub use legend::height as legend_height;

use crate::gia::{Analysis, PathKind};
use crate::mesh::Mesh;
use tiny_skia::{Color, Paint, PathBuilder, Pixmap, Stroke, Transform};

/// Which views to draw.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum View {
    /// The parameter domain.
    Uv,
    /// The world (orthographic).
    World,
    /// Both, side by side.
    #[default]
    Both,
}

/// Size and view of a picture.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RenderOptions {
    pub view: View,
    /// Side of one (square) view panel, in pixels.
    pub panel: u32,
}

impl Default for RenderOptions {
    fn default() -> Self {
        RenderOptions {
            view: View::Both,
            panel: 800,
        }
    }
}

/// Why a picture could not be made.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    #[error("picture size {0} pixels is out of range: use a panel size from 64 to 8192")]
    Size(u32),
    #[error("the analysis does not belong to this mesh ({analysis} vertices analysed, the mesh has {mesh})")]
    Mismatch { analysis: usize, mesh: usize },
    #[error("cannot encode the PNG: {0}")]
    Png(String),
}

/// Colour of each path kind (RGB). Also used by the legend.
pub fn kind_color(kind: PathKind) -> [u8; 3] {
    match kind {
        PathKind::Closed => [220, 30, 30],
        PathKind::LL => [30, 80, 230],
        PathKind::BLI => [20, 160, 50],
        PathKind::BLB => [0, 150, 160],
        PathKind::BB => [245, 135, 0],
        PathKind::BI => [200, 30, 200],
        PathKind::II => [130, 80, 30],
    }
}

/// Shade of inside regions (RGB, drawn opaque under the wireframe).
pub const INSIDE_COLOR: [u8; 3] = [255, 226, 120];
/// Colour of loop-vertex marks.
pub const LOOP_COLOR: [u8; 3] = [0, 0, 0];

/// Draws `analysis` of `mesh`.
pub fn render(
    mesh: &Mesh,
    analysis: &Analysis,
    opts: &RenderOptions,
) -> Result<Pixmap, RenderError> {
    if !(64..=8192).contains(&opts.panel) {
        return Err(RenderError::Size(opts.panel));
    }
    if analysis.vertices != mesh.vertex_count() {
        return Err(RenderError::Mismatch {
            analysis: analysis.vertices,
            mesh: mesh.vertex_count(),
        });
    }
    let panels = if opts.view == View::Both { 2 } else { 1 };
    let w = opts.panel * panels;
    let legend_h = legend::height(analysis, w);
    let h = opts.panel + legend_h;
    let mut pm = Pixmap::new(w, h).ok_or(RenderError::Size(opts.panel))?;
    pm.fill(Color::from_rgba8(246, 246, 242, 255));
    let inside = inside_mask(mesh, analysis);
    let p = opts.panel as f32;
    let mut x = 0.0;
    if opts.view != View::World {
        uv_view::draw(&mut pm, mesh, analysis, &inside, [x, 0.0, p, p]);
        x += p;
    }
    if opts.view != View::Uv {
        world_view::draw(&mut pm, mesh, analysis, &inside, [x, 0.0, p, p]);
    }
    legend::draw(&mut pm, analysis, [0.0, p, w as f32, legend_h as f32]);
    Ok(pm)
}

/// Draws and encodes as PNG.
pub fn render_png(
    mesh: &Mesh,
    analysis: &Analysis,
    opts: &RenderOptions,
) -> Result<Vec<u8>, RenderError> {
    render(mesh, analysis, opts)?
        .encode_png()
        .map_err(|e| RenderError::Png(e.to_string()))
}

/// Per vertex: in some path's inside region.
fn inside_mask(mesh: &Mesh, analysis: &Analysis) -> Vec<bool> {
    let mut m = vec![false; mesh.vertex_count()];
    for p in &analysis.paths {
        for &v in &p.inside_vertices {
            if let Some(x) = m.get_mut(v as usize) {
                *x = true;
            }
        }
    }
    m
}

pub(crate) fn paint(rgb: [u8; 3], alpha: u8) -> Paint<'static> {
    let mut p = Paint::default();
    p.set_color_rgba8(rgb[0], rgb[1], rgb[2], alpha);
    p.anti_alias = true;
    p
}

/// Strokes a polyline (closed if `closed`).
pub(crate) fn polyline(pm: &mut Pixmap, pts: &[[f32; 2]], closed: bool, rgb: [u8; 3], width: f32) {
    if pts.len() < 2 {
        return;
    }
    let mut pb = PathBuilder::new();
    pb.move_to(pts[0][0], pts[0][1]);
    for q in &pts[1..] {
        pb.line_to(q[0], q[1]);
    }
    if closed {
        pb.close();
    }
    if let Some(path) = pb.finish() {
        let stroke = Stroke {
            width,
            line_join: tiny_skia::LineJoin::Round,
            line_cap: tiny_skia::LineCap::Round,
            ..Default::default()
        };
        pm.stroke_path(
            &path,
            &paint(rgb, 255),
            &stroke,
            Transform::identity(),
            None,
        );
    }
}

/// Fills a triangle.
pub(crate) fn fill_tri(pm: &mut Pixmap, t: [[f32; 2]; 3], rgb: [u8; 3], alpha: u8) {
    let mut pb = PathBuilder::new();
    pb.move_to(t[0][0], t[0][1]);
    pb.line_to(t[1][0], t[1][1]);
    pb.line_to(t[2][0], t[2][1]);
    pb.close();
    if let Some(path) = pb.finish() {
        pm.fill_path(
            &path,
            &paint(rgb, alpha),
            tiny_skia::FillRule::Winding,
            Transform::identity(),
            None,
        );
    }
}

/// A filled disc with an outline.
pub(crate) fn disc(pm: &mut Pixmap, c: [f32; 2], r: f32, fill: [u8; 3], outline: [u8; 3]) {
    if let Some(path) = PathBuilder::from_circle(c[0], c[1], r) {
        pm.fill_path(
            &path,
            &paint(fill, 255),
            tiny_skia::FillRule::Winding,
            Transform::identity(),
            None,
        );
        let stroke = Stroke {
            width: 2.0,
            ..Default::default()
        };
        pm.stroke_path(
            &path,
            &paint(outline, 255),
            &stroke,
            Transform::identity(),
            None,
        );
    }
}

/// Maps points of a 2D box `lo..hi` into a panel `[x, y, w, h]` with a margin, keeping the
/// aspect ratio, `y` up.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Fit {
    s: f64,
    ox: f64,
    oy: f64,
    lo: [f64; 2],
}

impl Fit {
    pub(crate) fn new(lo: [f64; 2], hi: [f64; 2], panel: [f32; 4], margin: f32) -> Self {
        let w = (panel[2] - 2.0 * margin).max(1.0) as f64;
        let h = (panel[3] - 2.0 * margin).max(1.0) as f64;
        let dx = (hi[0] - lo[0]).max(1e-12);
        let dy = (hi[1] - lo[1]).max(1e-12);
        let s = (w / dx).min(h / dy);
        let s = if s.is_finite() { s } else { 1.0 };
        Fit {
            s,
            ox: panel[0] as f64 + margin as f64 + 0.5 * (w - s * dx),
            oy: panel[1] as f64 + margin as f64 + 0.5 * (h + s * dy),
            lo,
        }
    }

    pub(crate) fn map(&self, p: [f64; 2]) -> [f32; 2] {
        [
            (self.ox + (p[0] - self.lo[0]) * self.s) as f32,
            (self.oy - (p[1] - self.lo[1]) * self.s) as f32,
        ]
    }
}

#[cfg(test)]
mod tests;
