//! The `svdag` command.

use std::process::ExitCode;

fn main() -> ExitCode {
    // SIGINT / SIGTERM while a file is written: remove the temporary (the target keeps its old
    // content), then exit as an interrupted program does.
    let _ = ctrlc::set_handler(|| {
        svdag_core::remove_pending_outputs();
        std::process::exit(130);
    });
    match svdag_viewer::cli::run(std::env::args_os()) {
        Ok(code) => code,
        // A closed stdout (`svdag stats | head -1`) ends the program quietly, as Unix tools do.
        Err(e) if svdag_viewer::cli::is_broken_pipe(&e) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("svdag: error: {}", svdag_viewer::cli::one_line(&e));
            ExitCode::FAILURE
        }
    }
}
