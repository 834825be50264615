//! `untangle analyze MESH [--json]`: the global intersection analysis of one mesh file.

use super::{fail, write_stdout, EXIT_BAD_INPUT, EXIT_FAILURE};
use crate::gia::{self, GiaError};
use crate::io::{load_mesh_faces, text_summary, Report};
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
    super::start_thread_pool();
    let (mesh, topo, faces) = match load_mesh_faces(&args.mesh) {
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
        let mut s = Report::new(&analysis)
            .with_source(&topo, faces.as_deref())
            .to_json();
        s.push('\n');
        s
    } else {
        let mut s = text_summary(&analysis, &args.mesh.display().to_string());
        if let Some(sheets) = &topo.sheets {
            let at = s.find('\n').map_or(s.len(), |i| i + 1);
            s.insert_str(
                at,
                &if sheets.seam_edges > 0 {
                    format!(
                        "{} seam edge(s) with three or more triangles: analysed cut open into sheets\n",
                        sheets.seam_edges
                    )
                } else {
                    "fans of triangles meeting at a vertex: analysed cut open into sheets\n"
                        .to_string()
                },
            );
        }
        s
    };
    match write_stdout(&text) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => fail(format!("cannot write the report: {e}"), EXIT_FAILURE),
    }
}
