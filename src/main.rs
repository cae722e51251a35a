use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    let cli = daylit::cli::Cli::parse();
    daylit::interrupt::install();
    match daylit::cli::run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        // Stopped by Ctrl-C after cleaning up: the shell convention for SIGINT.
        Err(e) if daylit::interrupt::requested() && e.ends_with(daylit::interrupt::MESSAGE) => {
            eprintln!("error: {e}");
            ExitCode::from(130)
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
