//! The command line: `view`, `build`, `stats`, `verify`, `export` and `render`.
//!
//! INPUT is a mesh (`.obj`, `.gltf`, `.glb`, `.ply`, `.stl`, `.off`, voxelized at `--depth`), an ooc_svo_builder
//! `.octree` file or an `.svdag` file; left out, it is the bundled default model. Errors end the
//! process with a one-line message and a non-zero status, and no output file is left behind:
//! every file is written to a temporary name and renamed into place only when complete.
//! [`args`] holds the argument types, each command with only its own flags; `commands` runs them.

pub mod args;
mod commands;

pub use args::{Cli, Command, DEFAULT_MESH_DEPTH};

use clap::Parser;
use std::ffi::OsString;
use std::process::ExitCode;

/// Runs the command line given as `args` (program name first).
pub fn run(args: impl IntoIterator<Item = impl Into<OsString> + Clone>) -> anyhow::Result<ExitCode> {
    let cli = match Cli::try_parse_from(args) {
        Ok(c) => c,
        Err(e) => {
            // Help and version go to stdout with status 0; usage errors to stderr with 2.
            let code = if e.use_stderr() { 2 } else { 0 };
            e.print().ok();
            return Ok(ExitCode::from(code));
        }
    };
    // A budget variable that is set but unreadable is refused before any work, not passed over.
    svdag_core::MemoryBudget::try_from_environment()?;
    commands::run(cli).map_err(advise)?;
    Ok(ExitCode::SUCCESS)
}

/// Adds what a user of this binary can do about an error of the libraries, which speak of their
/// own terms only.
fn advise(e: anyhow::Error) -> anyhow::Error {
    let hint = if let Some(core) = e.downcast_ref::<svdag_core::Error>() {
        match core {
            svdag_core::Error::OverBudget { work: svdag_core::BudgetedWork::InMemoryBuild, .. } => {
                Some("use --streaming, a smaller depth, or --force to try anyway")
            }
            svdag_core::Error::OverBudget { work: svdag_core::BudgetedWork::StreamingBuild, .. } => {
                Some("use a smaller depth, or --force to try anyway")
            }
            svdag_core::Error::OverBudget { .. } => Some("use the DAG, a smaller depth, or set SVDAG_MEMORY_BUDGET_MB"),
            _ => None,
        }
    } else if let Some(gpu) = e.downcast_ref::<svdag_gpu::GpuError>() {
        match gpu {
            svdag_gpu::GpuError::NoAdapter { .. } => Some(
                "render with --cpu, or install a driver (Debian: apt-get install mesa-vulkan-drivers for the software one)",
            ),
            svdag_gpu::GpuError::TooLarge { .. } => Some("use the DAG or a smaller depth"),
            _ => None,
        }
    } else {
        None
    };
    match hint {
        Some(h) => anyhow::anyhow!("{e:#}; {h}"),
        None => e,
    }
}

/// The error and its causes on one line, `outer: inner: …`, each cause once: a cause whose text
/// the line already ends with (an error that prints its source and also returns it) is skipped.
pub fn one_line(e: &anyhow::Error) -> String {
    let mut line = String::new();
    for cause in e.chain() {
        let text = cause.to_string();
        if text.is_empty() || line.ends_with(&text) {
            continue;
        }
        if !line.is_empty() {
            line.push_str(": ");
        }
        line.push_str(&text);
    }
    line
}

/// Whether the error is a write to a closed pipe.
pub fn is_broken_pipe(e: &anyhow::Error) -> bool {
    e.chain().any(|c| {
        c.downcast_ref::<std::io::Error>().is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe)
            || c.downcast_ref::<svdag_core::Error>().is_some_and(
                |core| matches!(core, svdag_core::Error::Io { source, .. } if source.kind() == std::io::ErrorKind::BrokenPipe),
            )
    })
}
