//! The `slewlab` binary; see [`slewlab::cli`].

use clap::Parser;

fn main() -> std::process::ExitCode {
    slewlab::cli::main_with(slewlab::cli::Cli::parse())
}
