//! Two cards slotted into each other (a BI/BI pair) of other proportions than the built-in
//! `slotted_cards`: slot depth and position across the card from a quarter to three quarters.
//! Some cells of the matrix are asserted (clean, at most 5% RMS edge change, in both modes);
//! the whole matrix is printed by the ignored test
//! `cargo test --release --test it resolve_bibi -- --ignored --nocapture`.

use untangle::gia::analyze;
use untangle::resolve::{resolve, Mode, ResolveOptions, ResolveSummary};
use untangle::scenes::slotted_cards;

const SIZE: usize = 13;

fn run(depth: f64, across: f64, mode: Mode) -> (ResolveSummary, usize, bool) {
    let mesh = slotted_cards(SIZE, depth, across).mesh;
    let before = analyze(&mesh).unwrap();
    let opts = ResolveOptions {
        mode,
        ..Default::default()
    };
    let out = resolve(&mesh, &opts, |_| {}).unwrap();
    let clean = analyze(&out.mesh).unwrap().is_clean();
    (out.summary, before.intersecting_pairs.len(), clean)
}

#[test]
fn slotted_cards_of_other_proportions_resolve_within_5_percent() {
    for (depth, across) in [(0.3, 0.7), (0.7, 0.45), (0.6, 0.6), (0.7, 0.6), (0.7, 0.7)] {
        for mode in [Mode::Forces, Mode::Displace] {
            let (s, pairs, clean) = run(depth, across, mode);
            assert!(pairs > 0, "depth {depth} across {across}: not tangled");
            assert!(
                s.clean && clean,
                "depth {depth} across {across} {mode:?}: {s:?}"
            );
            assert!(
                s.rms_edge_change <= 0.05,
                "depth {depth} across {across} {mode:?}: RMS edge change {:.1}%",
                100.0 * s.rms_edge_change
            );
        }
    }
}

#[test]
#[ignore = "prints the depth x across matrix (about a minute)"]
fn print_the_matrix() {
    // Slot depths and positions from about a quarter to three quarters.
    let values = [0.3, 0.45, 0.6, 0.7];
    for mode in [Mode::Forces, Mode::Displace] {
        println!(
            "{mode:?}: RMS edge change / RMS displacement (iterations), rows depth, columns across"
        );
        print!("| depth \\ across |");
        for a in values {
            print!(" {a} |");
        }
        println!();
        println!("|---|{}", "---|".repeat(values.len()));
        for d in values {
            print!("| {d} |");
            for a in values {
                let (s, _, clean) = run(d, a, mode);
                let mark = if s.clean && clean { "" } else { " NOT CLEAN" };
                print!(
                    " {:.1}% / {:.1}% ({}){mark} |",
                    100.0 * s.rms_edge_change,
                    100.0 * s.rms_displacement,
                    s.iterations
                );
            }
            println!();
        }
    }
}
