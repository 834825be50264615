//! The `untangle` binary: parses the command line and hands it to [`untangle::cli`].

use clap::Parser;
use std::process::ExitCode;

fn main() -> ExitCode {
    untangle::cli::run(untangle::cli::Cli::parse())
}
