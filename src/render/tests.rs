use super::*;
use crate::response::test_meshes::closed_pair;

fn count_color(pm: &Pixmap, x0: u32, x1: u32, rgb: [u8; 3]) -> usize {
    let w = pm.width();
    pm.pixels()
        .iter()
        .enumerate()
        .filter(|(i, c)| {
            let x = *i as u32 % w;
            let c = c.demultiply();
            x >= x0 && x < x1 && c.alpha() == 255 && [c.red(), c.green(), c.blue()] == rgb
        })
        .count()
}

#[test]
fn both_views_show_the_paths_in_their_kind_colours() {
    let (mesh, _topo, a) = closed_pair(17);
    let opts = RenderOptions {
        view: View::Both,
        panel: 300,
    };
    let pm = render(&mesh, &a, &opts).unwrap();
    assert_eq!(
        (pm.width(), pm.height()),
        (600, 300 + legend::height(&a, 600))
    );
    let red = kind_color(PathKind::Closed);
    // The CLOSED colour in the uv panel, in the world panel (legend excluded by rows below).
    let panel_only = {
        let mut p = pm.clone();
        let w = p.width() as usize;
        for px in &mut p.pixels_mut()[w * 300..] {
            *px = tiny_skia::PremultipliedColorU8::TRANSPARENT;
        }
        p
    };
    assert!(
        count_color(&panel_only, 0, 300, red) > 100,
        "no CLOSED path in the uv view"
    );
    assert!(
        count_color(&panel_only, 300, 600, red) > 50,
        "no CLOSED path in the world view"
    );
    assert!(
        count_color(&panel_only, 0, 300, INSIDE_COLOR) > 100,
        "no inside shading"
    );
    // No path of another kind: its colour appears only in the legend swatch.
    assert_eq!(
        count_color(&panel_only, 0, 600, kind_color(PathKind::BI)),
        0
    );
    assert!(count_color(&pm, 0, 600, kind_color(PathKind::BI)) > 100);
    // Not blank: many distinct colours.
    let mut seen = std::collections::HashSet::new();
    for c in pm.pixels() {
        seen.insert((c.red(), c.green(), c.blue()));
    }
    assert!(seen.len() > 50, "{} colours", seen.len());
    let png = render_png(&mesh, &a, &opts).unwrap();
    assert_eq!(&png[1..4], b"PNG");
}

#[test]
fn single_views_and_bad_sizes() {
    let (mesh, _topo, a) = closed_pair(9);
    for view in [View::Uv, View::World] {
        let pm = render(&mesh, &a, &RenderOptions { view, panel: 200 }).unwrap();
        assert_eq!(
            (pm.width(), pm.height()),
            (200, 200 + legend::height(&a, 200))
        );
        assert!(legend::height(&a, 200) > legend::height(&a, 2000));
        let red = kind_color(PathKind::Closed);
        assert!(count_color(&pm, 0, 200, red) > 30);
    }
    assert!(matches!(
        render(
            &mesh,
            &a,
            &RenderOptions {
                view: View::Uv,
                panel: 10
            }
        ),
        Err(RenderError::Size(10))
    ));
    let mut b = a.clone();
    b.vertices = 3;
    assert!(matches!(
        render(&mesh, &b, &RenderOptions::default()),
        Err(RenderError::Mismatch { .. })
    ));
}
