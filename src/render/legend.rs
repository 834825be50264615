//! The legend strip: a swatch per path kind with its name and count, the inside-region shade
//! and the loop-vertex mark, in as many rows as the picture's width needs.

use super::{disc, font, kind_color, paint, INSIDE_COLOR, LOOP_COLOR};
use crate::gia::{Analysis, PathKind};
use tiny_skia::{Pixmap, Rect, Transform};

const SCALE: f32 = 2.0;
const SWATCH: f32 = 28.0;
const ROW: f32 = 36.0;
const PAD: f32 = 14.0;

/// What marks a legend entry.
enum Mark {
    Swatch([u8; 3]),
    Disc,
}

fn entries(analysis: &Analysis) -> Vec<(String, Mark)> {
    let counts = analysis.kind_counts();
    let mut e: Vec<(String, Mark)> = PathKind::ALL
        .iter()
        .enumerate()
        .map(|(i, k)| {
            (
                format!("{} {}", k.name(), counts[i]),
                Mark::Swatch(kind_color(*k)),
            )
        })
        .collect();
    e.push(("INSIDE".into(), Mark::Swatch(INSIDE_COLOR)));
    e.push(("LOOP VERTEX".into(), Mark::Disc));
    e
}

/// Top-left corners of the entries laid out in rows across `width`.
fn layout(entries: &[(String, Mark)], x0: f32, y0: f32, width: f32) -> Vec<[f32; 2]> {
    let (mut x, mut y) = (x0 + 16.0, y0 + PAD);
    let mut out = Vec::with_capacity(entries.len());
    for (label, _) in entries {
        let w = SWATCH + 8.0 + font::text_width(label, SCALE);
        if x > x0 + 16.0 && x + w > x0 + width - 8.0 {
            x = x0 + 16.0;
            y += ROW;
        }
        out.push([x, y]);
        x += w + 24.0;
    }
    out
}

/// Height of the legend strip for a picture `width` pixels wide.
pub fn height(analysis: &Analysis, width: u32) -> u32 {
    let e = entries(analysis);
    let last = layout(&e, 0.0, 0.0, width as f32)
        .last()
        .map_or(0.0, |p| p[1]);
    (last + ROW + PAD) as u32
}

/// Draws the legend into the box `[x, y, w, h]`.
pub fn draw(pm: &mut Pixmap, analysis: &Analysis, area: [f32; 4]) {
    let e = entries(analysis);
    for ((label, mark), [x, y]) in e.iter().zip(layout(&e, area[0], area[1], area[2])) {
        match mark {
            Mark::Swatch(rgb) => swatch(pm, x, y, SWATCH, *rgb),
            Mark::Disc => disc(
                pm,
                [x + SWATCH / 2.0, y + 11.0],
                6.0,
                [255, 255, 255],
                LOOP_COLOR,
            ),
        }
        font::draw_text(pm, label, x + SWATCH + 8.0, y + 4.0, SCALE, [30, 30, 30]);
    }
}

fn swatch(pm: &mut Pixmap, x: f32, y: f32, s: f32, rgb: [u8; 3]) {
    if let Some(r) = Rect::from_xywh(x, y, s, 22.0) {
        pm.fill_rect(r, &paint(rgb, 255), Transform::identity(), None);
    }
}
