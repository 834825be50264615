//! `untangle resolve IN.obj -o OUT.obj [--max-iters N] [--mode forces|displace] [--json]
//! [--settings FILE]`: offline untangling (see [`crate::resolve`]).
//!
//! Exit status: 0 when the written mesh is intersection-free, 1 when the iterations ran out
//! (the best mesh found is still written), 2 on bad input (unreadable or invalid mesh, bad
//! settings, unwritable output).

use crate::resolve::{resolve, Mode, ResolveOptions, ResolveSettings};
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
    /// Most analyse/correct/relax iterations.
    #[arg(long, default_value_t = 100)]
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
    /// snap_back) at the top level, the response's gains (`ResponseSettings`: stiffness,
    /// max_force, overshoot, ...) in a `[response]` table.
    #[arg(long, value_name = "FILE.toml")]
    pub settings: Option<PathBuf>,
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
    let settings = match &args.settings {
        Some(p) => ResolveSettings::load(p).map_err(|e| e.to_string())?,
        None => ResolveSettings::default(),
    };
    let (mesh, _topo) = crate::io::load_mesh(&args.input).map_err(|e| e.to_string())?;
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
    };
    let bar = progress_bar(args, opts.max_iters);
    let outcome = resolve(&mesh, &opts, |r| {
        if args.json {
            if let Ok(line) = serde_json::to_string(r) {
                let _ = super::write_stdout(&format!("{line}\n"));
            }
        }
        if let Some(b) = &bar {
            b.set_position(r.iteration as u64 + 1);
            b.set_message(format!("{} intersecting pairs", r.intersecting_pairs));
        }
    })
    .map_err(|e| {
        if !existed {
            let _ = std::fs::remove_file(&args.output);
        }
        e.to_string()
    })?;
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    write_mesh(args, file, &outcome.mesh)?;
    print_summary(args, &outcome.summary)?;
    Ok(outcome.summary.clean)
}

/// A progress bar on a terminal without `--json`.
fn progress_bar(args: &ResolveArgs, max_iters: usize) -> Option<indicatif::ProgressBar> {
    (!args.json && std::io::stderr().is_terminal()).then(|| {
        let b = indicatif::ProgressBar::new(max_iters as u64);
        b.set_style(
            indicatif::ProgressStyle::with_template(
                "{prefix} [{bar:30}] {pos}/{len} iterations  {msg}",
            )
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
fn print_summary(args: &ResolveArgs, s: &crate::resolve::ResolveSummary) -> Result<(), String> {
    if args.json {
        let line = serde_json::json!({ "summary": s });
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
        super::write_stdout(&format!("{line}\n")).map_err(|e| e.to_string())?;
    }
    Ok(())
}
