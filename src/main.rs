//! The `yaks-rs` binary: the command line over the `yaks` library.

mod cli;

use clap::Parser;

fn main() -> std::process::ExitCode {
    cli::run(cli::Cli::parse())
}
