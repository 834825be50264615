//! `untangle resolve IN.obj -o OUT.obj [--max-iters N] [--mode forces|displace] [--json]
//! [--settings FILE] [--thickness H]`: offline untangling (see [`crate::resolve`]).
//!
//! Exit status: 0 when the written mesh is intersection-free (and, with `--thickness`, every
//! pair of triangles sharing no vertex at least `H` apart), 1 when it stopped tangled or
//! the thickness was not met (the best mesh found is still written), 2 on bad input
//! (unreadable or invalid mesh, bad settings, a thickness not > 0, unwritable output).

use crate::mesh::Mesh;
use crate::resolve::{
    IterationReport, Mode, ResolveError, ResolveOptions, ResolveOutcome, ResolveSettings, Resolver,
};
use crate::view::Viewer;
use std::io::{IsTerminal, Write};
use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of `untangle resolve`.
/// `--mode`: how corrections are applied (the engine's [`Mode`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum ModeArg {
    /// Move vertices along the penalty forces.
    Forces,
    /// Direct separation: move inside vertices a bit more than half-way to their targets.
    Displace,
}

impl From<ModeArg> for Mode {
    fn from(m: ModeArg) -> Mode {
        match m {
            ModeArg::Forces => Mode::Forces,
            ModeArg::Displace => Mode::Displace,
        }
    }
}

#[derive(Debug, Clone, clap::Args)]
pub struct ResolveArgs {
    /// The tangled mesh (OBJ or PLY with uvs).
    pub input: PathBuf,
    /// Where to write the untangled mesh (OBJ). An OBJ input is written back as it was (faces,
    /// materials, groups) with the new positions and without normals; a PLY as triangles.
    #[arg(short, long)]
    pub output: PathBuf,
    /// Most analyse/correct/relax iterations (a safety net: a resolve that stops making progress
    /// stops by itself, saying so).
    #[arg(long, default_value_t = 1000)]
    pub max_iters: usize,
    /// How corrections are applied: penalty forces (eq. 4) or direct displacement.
    #[arg(long, value_enum, default_value_t = ModeArg::Forces)]
    pub mode: ModeArg,
    /// Print one JSON object per iteration and a final summary line instead of a progress bar.
    #[arg(long)]
    pub json: bool,
    /// Settings (TOML; every key optional, unknown keys are errors): the resolve's own keys
    /// (`ResolveSettings`: relax_iterations, far_mobility, moved_mobility, stall_iterations,
    /// polish_rounds, relax_rings, depth_rings, min_step, max_step, force_step, contact_step,
    /// snap_back, loose_piece_share, and the layer flip's flip_*) at the top level, the response's gains (`ResponseSettings`: stiffness,
    /// max_force, overshoot, ...) in a `[response]` table.
    #[arg(long, value_name = "FILE.toml")]
    pub settings: Option<PathBuf>,
    /// Once intersection-free, push apart every pair of triangles that share no vertex to at
    /// least this distance (world units of the mesh), for solvers that cannot start from
    /// touching cloth (IPC and its family). Exit 1 if it cannot be met.
    #[arg(long, value_name = "H")]
    pub thickness: Option<f64>,
    /// A view of every iteration (timeline `iteration`).
    #[command(flatten)]
    pub view: crate::view::ViewArgs,
}

/// Runs `untangle resolve`.
pub fn run(args: &ResolveArgs) -> ExitCode {
    match run_inner(args) {
        Ok(true) => ExitCode::SUCCESS,
        Ok(false) => ExitCode::from(1),
        Err(msg) => super::fail(msg, super::EXIT_BAD_INPUT),
    }
}

fn run_inner(args: &ResolveArgs) -> Result<bool, String> {
    super::start_thread_pool();
    if let Some(h) = args.thickness.filter(|h| !(h.is_finite() && *h > 0.0)) {
        return Err(format!("--thickness must be a finite number > 0, got {h}"));
    }
    let settings = match &args.settings {
        Some(p) => ResolveSettings::load(p).map_err(|e| e.to_string())?,
        None => ResolveSettings::default(),
    };
    let (mesh, _topo, faces) =
        crate::io::load_mesh_faces(&args.input).map_err(|e| e.to_string())?;
    // The output is opened before the work, so an unwritable path fails at once; an existing
    // file is truncated only when the result is written, and a file made here is removed again
    // if the work fails.
    let existed = args.output.exists();
    let file = std::fs::OpenOptions::new()
        .write(true)
        .create(true)
        .truncate(false)
        .open(&args.output)
        .map_err(|e| format!("cannot write {}: {e}", args.output.display()))?;
    let opts = ResolveOptions {
        max_iters: args.max_iters.max(1),
        mode: args.mode.into(),
        settings,
        thickness: args.thickness,
    };
    let viewer = match Viewer::open(&args.view) {
        Ok(v) => v,
        Err(e) => {
            if !existed {
                let _ = std::fs::remove_file(&args.output);
            }
            return Err(e.to_string());
        }
    };
    let bar = progress_bar(args);
    let mut first = 0u64;
    let on_iteration = |r: &IterationReport| {
        if args.json {
            if let Ok(line) = serde_json::to_string(r) {
                let _ = super::write_stdout(&format!("{line}\n"));
            }
        }
        if let Some(b) = &bar {
            // The bar fills as the pairs of the first analysis go: the iteration count is no
            // measure of progress (a resolve stops when it makes none).
            let pairs = r.intersecting_pairs as u64;
            if r.iteration == 0 {
                first = pairs;
                b.set_length(pairs.max(1));
            }
            b.set_position(first.saturating_sub(pairs));
            b.set_message(format!(
                "iteration {}: {pairs} of {first} intersecting pairs left",
                r.iteration + 1
            ));
        }
    };
    let outcome = run_resolver(&mesh, &opts, on_iteration, viewer.as_ref()).map_err(|e| {
        if !existed {
            let _ = std::fs::remove_file(&args.output);
        }
        e.to_string()
    })?;
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    write_mesh(args, file, &outcome.mesh)?;
    print_summary(args, &outcome.summary, faces.as_deref())?;
    let thick_ok = outcome.summary.thickness.as_ref().is_none_or(|t| t.met);
    if let Some(t) = outcome.summary.thickness.as_ref().filter(|t| !t.met) {
        eprintln!("untangle: {}", thickness_failure(t, faces.as_deref()));
    } else if args.thickness.is_some() && outcome.summary.thickness.is_none() {
        eprintln!("untangle: the thickness was not worked on: the mesh is still tangled");
    }
    Ok(outcome.summary.clean
        && thick_ok
        && (args.thickness.is_none() || outcome.summary.thickness.is_some()))
}

/// The resolve, each iteration's mesh and analysis logged to `viewer` (timeline `iteration`),
/// and the mesh it gives last.
fn run_resolver(
    mesh: &Mesh,
    opts: &ResolveOptions,
    mut on_iteration: impl FnMut(&IterationReport),
    viewer: Option<&Viewer>,
) -> Result<ResolveOutcome, ResolveError> {
    let mut resolver = Resolver::new(mesh, opts)?;
    loop {
        if let Some(v) = viewer {
            v.resolve_iteration(
                resolver.next_iteration(),
                resolver.mesh(),
                resolver.analysis(),
            );
        }
        if !resolver.step(&mut on_iteration)? {
            break;
        }
    }
    let last = resolver.next_iteration();
    let outcome = resolver.finish();
    if let Some(v) = viewer {
        // The mesh written (the best seen, polished when clean), one step after the last; the
        // view is no reason to fail the resolve.
        let analysed = crate::mesh::Topology::build(&outcome.mesh)
            .map_err(|e| e.to_string())
            .and_then(|topo| {
                crate::gia::analyze_with_topology(&outcome.mesh, &topo).map_err(|e| e.to_string())
            });
        match analysed {
            Ok(analysis) => v.resolve_iteration(last, &outcome.mesh, &analysis),
            Err(e) => tracing::warn!("the view has no last step: {e}"),
        }
        v.flush();
    }
    Ok(outcome)
}

/// A progress bar on a terminal without `--json`: the share of the first analysis's
/// intersecting pairs gone.
fn progress_bar(args: &ResolveArgs) -> Option<indicatif::ProgressBar> {
    (!args.json && std::io::stderr().is_terminal()).then(|| {
        let b = indicatif::ProgressBar::new(1);
        b.set_style(
            indicatif::ProgressStyle::with_template("{prefix} [{bar:30}] {msg}")
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
                .progress_chars("=> "),
        );
        b.set_prefix("resolving");
        b
    })
}

/// Writes the result into the opened output `file`: an OBJ input is written back as it was,
/// with the new positions (see `io::rewrite_obj`); any other as a plain triangle OBJ.
fn write_mesh(
    args: &ResolveArgs,
    mut file: std::fs::File,
    mesh: &crate::mesh::Mesh,
) -> Result<(), String> {
    use std::io::Seek;
    file.set_len(0)
        .and_then(|()| file.rewind())
        .map_err(|e| format!("cannot write {}: {e}", args.output.display()))?;
    let mut w = std::io::BufWriter::new(file);
    let is_obj = crate::io::MeshFormat::from_path(&args.input) == Some(crate::io::MeshFormat::Obj);
    let written = if is_obj {
        std::fs::File::open(&args.input).and_then(|f| {
            crate::io::rewrite_obj(std::io::BufReader::new(f), &mesh.positions, &mut w)
        })
    } else {
        crate::io::write_obj(mesh, &mut w)
    };
    written
        .and_then(|()| w.flush())
        .map_err(|e| format!("cannot write {}: {e}", args.output.display()))
}

/// The summary line: JSON with `--json`, else text.
fn print_summary(
    args: &ResolveArgs,
    s: &crate::resolve::ResolveSummary,
    faces: Option<&[u32]>,
) -> Result<(), String> {
    if args.json {
        let mut summary = serde_json::to_value(s).map_err(|e| e.to_string())?;
        // The intersecting pair of each path left, also as the file's faces (from 1).
        if let (Some(f), Some(paths)) = (faces, summary.get_mut("left_paths")) {
            for (path, left) in paths
                .as_array_mut()
                .into_iter()
                .flatten()
                .zip(&s.left_paths)
            {
                if let Some(pair) = left.pair {
                    path["faces"] = serde_json::json!(pair.map(|t| face_of(t, f) + 1));
                }
            }
        }
        let line = serde_json::json!({ "summary": summary });
        super::write_stdout(&format!("{line}\n")).map_err(|e| e.to_string())?;
    } else {
        let line = format!(
            "{}: {} after {} iteration(s) ({} -> {} intersecting pairs); RMS edge change {:.2}%, RMS displacement {:.2}% of the diagonal; wrote {}",
            args.input.display(),
            if s.clean { "intersection-free" } else { "still tangled" },
            s.iterations,
            s.initial_pairs,
            s.final_pairs,
            100.0 * s.rms_edge_change,
            100.0 * s.rms_displacement,
            args.output.display()
        );
        let line = match &s.stopped {
            Some(why) => format!("{line}; stopped early: {why}"),
            None => line,
        };
        let line = match &s.left {
            Some(left) => format!("{line}; {left}"),
            None => line,
        };
        let line = if s.left_paths.is_empty() {
            line
        } else {
            format!("{line}; where: {}", where_left(&s.left_paths, faces))
        };
        let line = match &s.thickness {
            Some(t) if t.met => format!(
                "{line}; thickness {} met: vertices and triangles, edges and edges at least {} apart ({} push rounds, {} vertices moved, RMS edge change {:.2}% of the clean mesh)",
                t.target,
                distance_text(t),
                t.rounds,
                t.moved_vertices,
                100.0 * t.rms_edge_change
            ),
            Some(t) => format!("{line}; {}", thickness_failure(t, faces)),
            None => line,
        };
        super::write_stdout(&format!("{line}\n")).map_err(|e| e.to_string())?;
    }
    Ok(())
}

/// The smallest distance of a separation, in words.
fn distance_text(t: &crate::resolve::ThicknessReport) -> String {
    match t.min_distance {
        Some(d) => format!("{d:.6}"),
        None => format!("more than {}", 2.0 * t.target),
    }
}

/// The input face (0-based) of triangle `t` of the analysed mesh.
fn face_of(t: u32, faces: &[u32]) -> u32 {
    faces.get(t as usize).copied().unwrap_or(t)
}

/// Triangle `t` of the analysed mesh as the file numbers it: an OBJ's face from 1 (a quad is
/// one face), else the 0-based triangle.
fn triangle_name(t: u32, faces: Option<&[u32]>) -> String {
    match faces {
        Some(f) => format!("face {} (from 1)", face_of(t, f).saturating_add(1)),
        None => format!("triangle {t} (from 0)"),
    }
}

/// Vertex `v` as the file numbers it (from 1 in an OBJ).
fn vertex_name(v: u32, faces: Option<&[u32]>) -> String {
    match faces {
        Some(_) => format!("{} (from 1)", v.saturating_add(1)),
        None => format!("{v} (from 0)"),
    }
}

/// Where each path left is: two of its intersecting triangles and its loop vertices.
fn where_left(paths: &[crate::resolve::LeftPath], faces: Option<&[u32]>) -> String {
    paths
        .iter()
        .map(|p| {
            let mut at = format!("path {}", p.id);
            if let Some([a, b]) = p.pair {
                at += &format!(
                    ": {} intersects {}",
                    triangle_name(a, faces),
                    triangle_name(b, faces)
                );
            }
            if !p.loop_vertices.is_empty() {
                let vs: Vec<String> = p
                    .loop_vertices
                    .iter()
                    .map(|&v| vertex_name(v, faces))
                    .collect();
                at += &format!(", loop vertex {}", vs.join(" and "));
            }
            at
        })
        .collect::<Vec<_>>()
        .join("; ")
}

/// What a separation that did not meet its thickness got to.
fn thickness_failure(t: &crate::resolve::ThicknessReport, faces: Option<&[u32]>) -> String {
    let pair = t
        .closest_pair
        .map(|[a, b]| {
            format!(
                " (between {} and {})",
                triangle_name(a, faces),
                triangle_name(b, faces)
            )
        })
        .unwrap_or_default();
    let fold = t
        .tight_fold
        .map(|f| {
            let v = if faces.is_some() {
                format!("vertex {} (from 1)", f.vertex + 1)
            } else {
                format!("vertex {} (from 0)", f.vertex)
            };
            format!(
                " ({v}, beyond which lies {})",
                triangle_name(f.triangle, faces)
            )
        })
        .unwrap_or_default();
    format!(
        "thickness {} NOT met: got to {}{pair}, {} pairs of triangles still closer, after {} push rounds (RMS edge change {:.2}% of the clean mesh): {}{fold}",
        t.target,
        distance_text(t),
        t.pairs_below,
        t.rounds,
        100.0 * t.rms_edge_change,
        t.stopped.as_deref().unwrap_or("the pushes did not reach it")
    )
}
