//! The command line: one file a subcommand, each with its clap arguments and a `run` function.
//! `src/main.rs` only parses and dispatches here.
//!
//! Exit codes: 0 when the command did its job (`analyze` exits 0 on a tangled mesh too),
//! [`EXIT_BAD_INPUT`] (2) on bad input (an unreadable or invalid mesh, an unknown scene),
//! [`EXIT_FAILURE`] (1) when something else failed (e.g. stdout closed). Errors are one line on
//! stderr starting with `error: `.

pub mod analyze;
pub mod demo;
pub mod mock;
pub mod render;
pub mod replay;
pub mod resolve;
pub mod scene;
pub mod serve;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

/// Exit code for bad input.
pub const EXIT_BAD_INPUT: u8 = 2;
/// Exit code for any other failure.
pub const EXIT_FAILURE: u8 = 1;

/// Keeps simulated cloth untangled: global intersection analysis of cloth meshes.
#[derive(Debug, Parser)]
#[command(name = "untangle", version, about)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// The demo: a daemon and the bundled mock publisher as two processes, shown live.
    Demo(demo::DemoArgs),
    /// The sidecar daemon: analyse every frame a simulator publishes, answer with corrections.
    Serve(serve::ServeArgs),
    /// The bundled mock publisher: a small cloth simulator coupled to a daemon.
    Mock(mock::MockArgs),
    /// Play a recorded stream (`demo --record`) into a daemon.
    Replay(replay::ReplayArgs),
    /// Find and classify every intersection path of a mesh (OBJ or PLY).
    Analyze(analyze::AnalyzeArgs),
    /// Untangle a modelled garment offline: analyse, correct, relax, until intersection-free.
    Resolve(resolve::ResolveArgs),
    /// Draw a mesh's paths, loop vertices and inside regions (uv and world views) to a PNG.
    Render(render::RenderArgs),
    /// Write a built-in scene as OBJ (or list the scenes).
    Scene(scene::SceneArgs),
}

/// Runs a parsed command line.
pub fn run(cli: Cli) -> ExitCode {
    match cli.command {
        Command::Demo(a) => demo::run(&a),
        Command::Serve(a) => serve::run(&a),
        Command::Mock(a) => mock::run(&a),
        Command::Replay(a) => replay::run(&a),
        Command::Analyze(a) => analyze::run(&a),
        Command::Resolve(a) => resolve::run(&a),
        Command::Render(a) => render::run(&a),
        Command::Scene(a) => scene::run(&a),
    }
}

/// Starts the analysis's thread pool (rayon's global one) before a command reads its input, so
/// that its threads come up while the file is parsed instead of on the analysis's first
/// parallel step.
pub(crate) fn start_thread_pool() {
    rayon::spawn(|| {});
}

/// Prints `error: <message>` as one line on stderr and returns `code`.
pub fn fail(message: impl std::fmt::Display, code: u8) -> ExitCode {
    let one_line = message.to_string().replace(['\n', '\r'], " ");
    eprintln!("error: {one_line}");
    ExitCode::from(code)
}

/// Writes `text` to stdout; a full disk is an error, never a panic. A reader that stops early
/// (`untangle analyze big.obj | head`) is not an error.
pub(crate) fn write_stdout(text: &str) -> std::io::Result<()> {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    quiet_if_closed(out.write_all(text.as_bytes()).and_then(|()| out.flush()))
}

/// Treats a closed stdout (broken pipe) as success.
pub(crate) fn quiet_if_closed(r: std::io::Result<()>) -> std::io::Result<()> {
    match r {
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
        r => r,
    }
}
