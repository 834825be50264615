//! `untangle analyze MESH [--json]`: the global intersection analysis of one mesh file.

use super::{fail, write_stdout, EXIT_BAD_INPUT, EXIT_FAILURE};
use crate::gia::{self, GiaError};
use crate::io::{load_mesh, text_summary, Report};
use clap::Args;
use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of `untangle analyze`.
#[derive(Debug, Args)]
pub struct AnalyzeArgs {
    /// The mesh: a .obj (with `vt` uvs and `f v/vt` faces) or a .ply file.
    pub mesh: PathBuf,
    /// Print exactly the JSON report on stdout instead of the summary.
    #[arg(long)]
    pub json: bool,
}

/// Loads, validates and analyses the mesh; prints the report. Exit 0 when analysed (tangled or
/// not), 2 on bad input, 1 if the analysis itself fails (an internal error, reported, never a
/// panic).
pub fn run(args: &AnalyzeArgs) -> ExitCode {
    let (mesh, topo) = match load_mesh(&args.mesh) {
        Ok(m) => m,
        Err(e) => return fail(e, EXIT_BAD_INPUT),
    };
    let analysis = match gia::analyze_with_topology(&mesh, &topo) {
        Ok(a) => a,
        Err(e @ GiaError::Mesh(_)) => {
            return fail(format!("{}: {e}", args.mesh.display()), EXIT_BAD_INPUT)
        }
        Err(e) => {
            return fail(
                format!("{}: analysis failed: {e}", args.mesh.display()),
                EXIT_FAILURE,
            )
        }
    };
    let text = if args.json {
        let mut s = Report::new(&analysis).to_json();
        s.push('\n');
        s
    } else {
        text_summary(&analysis, &args.mesh.display().to_string())
    };
    match write_stdout(&text) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => fail(format!("cannot write the report: {e}"), EXIT_FAILURE),
    }
}
