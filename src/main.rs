//! The `slewlab` binary; see [`slewlab::cli`].

use clap::Parser;

fn main() -> std::process::ExitCode {
    // A closed pipe (`slewlab modes ... | head`) ends the process quietly, as it ends other
    // Unix tools, rather than as a panic in `println!` (exit 101). `design` and `loop`
    // write their files before their tables, so they lose nothing to it.
    // SAFETY: resetting a signal's disposition to the default before any thread starts.
    #[cfg(unix)]
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    slewlab::cli::main_with(slewlab::cli::Cli::parse())
}
