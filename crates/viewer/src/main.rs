//! The `svdag` command.

use std::process::ExitCode;

fn main() -> ExitCode {
    match svdag_viewer::cli::run(std::env::args_os()) {
        Ok(code) => code,
        Err(e) => {
            // One line: the error and its causes, joined.
            eprintln!("svdag: error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
