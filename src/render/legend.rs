//! The legend strip: a swatch per path kind with its name and count, the inside-region shade
//! and the loop-vertex mark.

use super::{disc, font, kind_color, paint, INSIDE_COLOR, LOOP_COLOR};
use crate::gia::{Analysis, PathKind};
use tiny_skia::{Pixmap, Rect, Transform};

/// Draws the legend into the box `[x, y, w, h]`.
pub fn draw(pm: &mut Pixmap, analysis: &Analysis, area: [f32; 4]) {
    let counts = analysis.kind_counts();
    let scale = 2.0;
    let sw = 28.0;
    let mut x = area[0] + 16.0;
    let mut y = area[1] + 14.0;
    let row_h = 36.0;
    let mut item = |pm: &mut Pixmap, label: &str, draw_swatch: &dyn Fn(&mut Pixmap, f32, f32)| {
        let wlab = font::text_width(label, scale);
        if x + sw + 10.0 + wlab > area[0] + area[2] - 8.0 {
            x = area[0] + 16.0;
            y += row_h;
        }
        draw_swatch(pm, x, y);
        font::draw_text(pm, label, x + sw + 8.0, y + 4.0, scale, [30, 30, 30]);
        x += sw + 8.0 + wlab + 24.0;
    };
    for (i, k) in PathKind::ALL.iter().enumerate() {
        let rgb = kind_color(*k);
        let label = format!("{} {}", k.name(), counts[i]);
        item(pm, &label, &|pm, x, y| swatch(pm, x, y, sw, rgb));
    }
    item(pm, "INSIDE", &|pm, x, y| swatch(pm, x, y, sw, INSIDE_COLOR));
    item(pm, "LOOP VERTEX", &|pm, x, y| {
        disc(
            pm,
            [x + sw / 2.0, y + 11.0],
            6.0,
            [255, 255, 255],
            LOOP_COLOR,
        )
    });
}

fn swatch(pm: &mut Pixmap, x: f32, y: f32, s: f32, rgb: [u8; 3]) {
    if let Some(r) = Rect::from_xywh(x, y, s, 22.0) {
        pm.fill_rect(r, &paint(rgb, 255), Transform::identity(), None);
    }
}
