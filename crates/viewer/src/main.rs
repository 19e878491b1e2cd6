//! The `svdag` command.
#![forbid(unsafe_code)]

#[cfg(not(target_arch = "wasm32"))]
use std::process::ExitCode;

/// In the browser the page calls this on load (wasm-bindgen's start): it starts the viewer on
/// the page's canvas.
#[cfg(target_arch = "wasm32")]
fn main() {
    svdag_viewer::web::start();
}

#[cfg(not(target_arch = "wasm32"))]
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
