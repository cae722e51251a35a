use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    let cli = daylit::cli::Cli::parse();
    match daylit::cli::run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
