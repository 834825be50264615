//! TEMPORARY development entry point, until the lead wires `serve`, `mock`, `demo` and `replay`
//! into `src/cli/mod.rs`: the same command files, compiled here against the library, with the
//! same `fail` / exit-code helpers as `untangle::cli`.

pub use untangle::{mock, serve};

mod cli;

use clap::{Parser, Subcommand};

#[derive(Parser)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    Serve(cli::serve::ServeArgs),
    Mock(cli::mock::MockArgs),
    Demo(cli::demo::DemoArgs),
    Replay(cli::replay::ReplayArgs),
}

fn main() -> std::process::ExitCode {
    match Cli::parse().command {
        Command::Serve(a) => cli::serve::run(&a),
        Command::Mock(a) => cli::mock::run(&a),
        Command::Demo(a) => cli::demo::run(&a),
        Command::Replay(a) => cli::replay::run(&a),
    }
}
