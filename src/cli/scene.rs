//! `untangle scene NAME [-o FILE.obj] [--size N]`, `untangle scene --list`: the built-in scenes.

use super::{fail, write_stdout, EXIT_BAD_INPUT, EXIT_FAILURE};
use crate::io::write_obj;
use crate::scenes;
use clap::Args;
use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of `untangle scene`.
#[derive(Debug, Args)]
pub struct SceneArgs {
    /// The scene's name (see --list).
    #[arg(required_unless_present = "list")]
    pub name: Option<String>,
    /// Write the OBJ here instead of stdout.
    #[arg(short, long)]
    pub output: Option<PathBuf>,
    /// Resolution (grid vertices along a side); the scene's default when absent.
    #[arg(long)]
    pub size: Option<usize>,
    /// List the scene names, one a line.
    #[arg(long)]
    pub list: bool,
}

/// Lists the scenes, or builds one and writes it as OBJ.
pub fn run(args: &SceneArgs) -> ExitCode {
    if args.list {
        let mut s = String::new();
        for n in scenes::NAMES {
            s.push_str(n);
            s.push('\n');
        }
        return match write_stdout(&s) {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => fail(format!("cannot write the list: {e}"), EXIT_FAILURE),
        };
    }
    let name = args.name.as_deref().unwrap_or_default();
    let mesh = match scenes::build(name, args.size) {
        Ok(m) => m,
        Err(e) => return fail(e, EXIT_BAD_INPUT),
    };
    let written = match &args.output {
        Some(path) => std::fs::File::create(path)
            .and_then(|f| write_obj(&mesh, f))
            .map_err(|e| format!("cannot write {}: {e}", path.display())),
        None => write_obj(&mesh, std::io::stdout().lock())
            .map_err(|e| format!("cannot write the scene: {e}")),
    };
    match written {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => fail(e, EXIT_FAILURE),
    }
}
