//! Atomic file output: write to a temporary file beside the target, then rename it into place.
//!
//! An interrupted or failed write never leaves a partial file under the target name: the
//! temporary file is removed when anything fails, and a rename within one directory is atomic.

use crate::{Error, Result};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// Writes `path` atomically with `write`, which gets a buffered writer.
pub fn write_atomically(
    path: impl AsRef<Path>,
    write: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
) -> Result<()> {
    let mut files = AtomicFiles::new();
    files.write(path.as_ref(), write)?;
    files.commit()
}

/// A set of files written to temporaries and renamed into place together by [`commit`](Self::commit);
/// dropped uncommitted, it removes them all.
#[derive(Default)]
pub struct AtomicFiles {
    pending: Vec<(tempfile::TempPath, PathBuf)>,
}

impl AtomicFiles {
    /// An empty set.
    pub fn new() -> Self {
        Self::default()
    }

    /// Writes one file's content to a temporary file in the target's directory.
    pub fn write(&mut self, path: &Path, write: impl FnOnce(&mut dyn Write) -> std::io::Result<()>) -> Result<()> {
        let dir = match path.parent() {
            Some(p) if !p.as_os_str().is_empty() => p,
            _ => Path::new("."),
        };
        let io = |e| Error::io(path, e);
        let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
        let prefix = format!(".{name}.");
        let mut builder = tempfile::Builder::new();
        builder.prefix(&prefix).suffix(".tmp");
        // Temporary files are private by default; the finished file gets the usual mode (umask applies).
        #[cfg(unix)]
        builder.permissions(std::os::unix::fs::PermissionsExt::from_mode(0o666));
        let tmp = builder.tempfile_in(dir).map_err(io)?;
        let (file, tmp_path) = tmp.into_parts();
        let mut w = BufWriter::with_capacity(1 << 20, file);
        write(&mut w).map_err(io)?;
        let file = w.into_inner().map_err(|e| io(e.into_error()))?;
        file.sync_all().map_err(io)?;
        self.pending.push((tmp_path, path.to_owned()));
        Ok(())
    }

    /// Renames every temporary into place. If a rename fails, the files already renamed are
    /// removed again, so the set appears whole or not at all.
    pub fn commit(self) -> Result<()> {
        let mut done: Vec<PathBuf> = Vec::new();
        let mut pending = self.pending.into_iter();
        for (tmp, target) in pending.by_ref() {
            if let Err(e) = tmp.persist(&target) {
                for d in &done {
                    let _ = std::fs::remove_file(d);
                }
                return Err(Error::io(&target, e.error));
            }
            done.push(target);
        }
        Ok(())
    }
}
