//! TEMPORARY development entry point (until the lead wires these commands into `src/main.rs`):
//! the same subcommands as the `untangle` binary's serve, mock, demo and replay.

#[path = "../src/cli/demo.rs"]
mod demo;
#[path = "../src/cli/mock.rs"]
mod mock;
#[path = "../src/cli/replay.rs"]
mod replay;
#[path = "../src/cli/serve.rs"]
mod serve;

use clap::{Parser, Subcommand};

#[derive(Parser)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    Serve(serve::ServeArgs),
    Mock(mock::MockArgs),
    Demo(demo::DemoArgs),
    Replay(replay::ReplayArgs),
}

fn main() -> std::process::ExitCode {
    let result = match Cli::parse().command {
        Command::Serve(a) => serve::run(a),
        Command::Mock(a) => mock::run(a),
        Command::Demo(a) => demo::run(a),
        Command::Replay(a) => replay::run(a),
    };
    match result {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            std::process::ExitCode::FAILURE
        }
    }
}
