//! `untangle render MESH.obj -o OUT.png [--view uv|world|both] [--size N]`: a picture of the
//! analysis (see [`crate::render`]). Exit status 0 on success, 2 on bad input.

use crate::render::{render_png, RenderOptions, View};
use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of `untangle render`.
#[derive(Debug, Clone, clap::Args)]
pub struct RenderArgs {
    /// The mesh to analyse and draw (OBJ or PLY with uvs).
    pub input: PathBuf,
    /// Where to write the picture (PNG).
    #[arg(short, long)]
    pub output: PathBuf,
    /// The parameter domain, the world, or both side by side.
    #[arg(long, value_enum, default_value_t = View::Both)]
    pub view: View,
    /// Side of one view panel in pixels (64 to 8192).
    #[arg(long, default_value_t = 800)]
    pub size: u32,
}

/// Runs `untangle render`.
pub fn run(args: &RenderArgs) -> ExitCode {
    match run_inner(args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(msg) => super::fail(msg, super::EXIT_BAD_INPUT),
    }
}

fn run_inner(args: &RenderArgs) -> Result<(), String> {
    super::start_thread_pool();
    let (mesh, topo) = crate::io::load_mesh(&args.input).map_err(|e| e.to_string())?;
    let analysis = crate::gia::analyze_with_topology(&mesh, &topo).map_err(|e| e.to_string())?;
    let png = render_png(
        &mesh,
        &analysis,
        &RenderOptions {
            view: args.view,
            panel: args.size,
        },
    )
    .map_err(|e| e.to_string())?;
    std::fs::write(&args.output, png)
        .map_err(|e| format!("cannot write {}: {e}", args.output.display()))
}
