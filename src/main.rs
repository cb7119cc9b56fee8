//! The `clutchsim` executable: parse, run, report.

use std::process::ExitCode;

use clap::Parser as _;

fn main() -> ExitCode {
    let cli = clutchsim::cli::Cli::parse();
    match clutchsim::cli::run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => clutchsim::cli::report(&e),
    }
}
