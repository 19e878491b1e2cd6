//! Files in and out, safely.
//!
//! - **Inputs** are read only when they are regular files (not a device such as `/dev/zero`, a
//!   pipe or a folder, symlinks followed) no larger than the memory budget allows, and never past
//!   that size even if the file grows while it is read.
//! - **Outputs** are written to a temporary file in the target's folder and renamed into place
//!   when complete, so an interrupted or failed write never leaves a partial file under the target
//!   name and never touches the old one. On Linux the temporary is an unnamed `O_TMPFILE` while it
//!   is written (nothing is left even after `SIGKILL`) and gets a name only for the final rename;
//!   elsewhere, and where the file system lacks `O_TMPFILE`, it is a named temporary, registered so
//!   that [`remove_pending_outputs`] (for signal handlers) can delete it. Targets that exist and
//!   are not regular files are refused; a replaced file keeps its permissions.
//! - A set of outputs ([`AtomicFiles`]) appears whole or not at all: old files are moved aside
//!   first and put back if any rename fails.

use crate::budget::{Limit, MemoryBudget};
use crate::{Error, Result};
use std::fs::File;
use std::io::{BufWriter, Read, Write};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// Opens `path` for reading when it is a regular file within the input limit of `budget`;
/// returns the file and its length.
pub(crate) fn open_input(path: &Path, budget: &MemoryBudget) -> Result<(File, u64)> {
    let io = |e| Error::io(path, e);
    let file = File::open(path).map_err(io)?;
    let meta = file.metadata().map_err(io)?;
    if !meta.is_file() {
        return Err(Error::NotARegularFile { path: path.to_owned() });
    }
    Limit::InputFileBytes.check(meta.len(), budget)?;
    Ok((file, meta.len()))
}

/// Reads a whole input file (see [`open_input`]), at most its size when opened.
pub(crate) fn read_input(path: &Path, budget: &MemoryBudget) -> Result<Vec<u8>> {
    let (file, len) = open_input(path, budget)?;
    #[cfg(unix)]
    if len >= PARALLEL_READ_BYTES {
        return read_in_parallel(&file, len).map_err(|e| Error::io(path, e));
    }
    let mut bytes = Vec::with_capacity(len as usize);
    file.take(len).read_to_end(&mut bytes).map_err(|e| Error::io(path, e))?;
    Ok(bytes)
}

/// From this size on an input is read on all cores: one thread's copy out of the page cache, with
/// the page faults of the new buffer, took 0.2 s of a 460 MB `.octreenodes` file's 0.65 s import.
#[cfg(unix)]
const PARALLEL_READ_BYTES: u64 = 64 << 20;

/// The first `len` bytes of `file`, read as chunks at their offsets on all cores into a zeroed
/// buffer (whose pages are first touched by the reads). A file that shrank while it was read
/// gives the bytes up to the first chunk found short, as a sequential read would.
#[cfg(unix)]
fn read_in_parallel(file: &File, len: u64) -> std::io::Result<Vec<u8>> {
    use rayon::prelude::*;
    use std::os::unix::fs::FileExt;
    const CHUNK: usize = 8 << 20;
    let mut bytes = vec![0u8; len as usize];
    let got: Vec<std::io::Result<usize>> = bytes
        .par_chunks_mut(CHUNK)
        .enumerate()
        .map(|(i, chunk)| {
            let mut filled = 0;
            while filled < chunk.len() {
                match file.read_at(&mut chunk[filled..], (i * CHUNK + filled) as u64) {
                    Ok(0) => break,
                    Ok(n) => filled += n,
                    Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                    Err(e) => return Err(e),
                }
            }
            Ok(filled)
        })
        .collect();
    let mut total = 0;
    for (g, chunk_len) in got.into_iter().zip(bytes.chunks(CHUNK).map(<[u8]>::len)) {
        let n = g?;
        total += n;
        if n < chunk_len {
            break;
        }
    }
    bytes.truncate(total);
    Ok(bytes)
}

/// `base/relative` when `relative` is a plain relative path that stays inside `base` (no root, no
/// drive, no `..`): the one policy for files a mesh refers to (glTF buffers, OBJ material
/// libraries, textures).
#[cfg(any(feature = "obj", feature = "gltf"))]
pub(crate) fn inside(base: &Path, relative: &str) -> Option<PathBuf> {
    use std::path::Component;
    let rel = Path::new(relative);
    rel.components().all(|c| matches!(c, Component::Normal(_) | Component::CurDir)).then(|| base.join(rel))
}

/// A file a mesh refers to (a material library, a texture) read whole: `relative` inside `base`
/// ([`inside`]) and within `budget`'s input limit, or why not.
#[cfg(any(feature = "obj", feature = "gltf"))]
pub(crate) fn read_inside(
    base: &Path,
    relative: &str,
    budget: &MemoryBudget,
) -> std::result::Result<Vec<u8>, crate::error::ResourceProblem> {
    use crate::error::ResourceProblem;
    let file = inside(base, relative).ok_or(ResourceProblem::OutsideFolder)?;
    read_input(&file, budget).map_err(|e| match e {
        Error::Io { source, .. } => ResourceProblem::Io(source),
        Error::NotARegularFile { .. } => ResourceProblem::NotARegularFile,
        _ => ResourceProblem::TooLarge,
    })
}

/// Named temporaries on disk right now, for [`remove_pending_outputs`].
static PENDING: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

/// Set by [`remove_pending_outputs`] (with [`PENDING`] held): no named temporary is made, and no
/// output renamed into place, after it.
static ENDING: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// Runs `step`, a change on disk that makes or takes away a named temporary, with the list of
/// pending temporaries held, `step` itself updating it: a signal's [`remove_pending_outputs`]
/// then finds the disk and the list agreeing. Refused once that has run (the program is ending):
/// a temporary made or renamed between the handler's removal and the program's exit was left
/// behind, or replaced the target of a program reported as interrupted.
fn while_listed<T>(step: impl FnOnce(&mut Vec<PathBuf>) -> std::io::Result<T>) -> std::io::Result<T> {
    let mut pending = PENDING.lock().unwrap_or_else(|e| e.into_inner());
    if ENDING.load(std::sync::atomic::Ordering::SeqCst) {
        return Err(std::io::Error::new(std::io::ErrorKind::Interrupted, "the program is ending on a signal"));
    }
    step(&mut pending)
}

fn unregister(path: &Path) {
    PENDING.lock().unwrap_or_else(|e| e.into_inner()).retain(|p| p != path);
}

/// Deletes the temporary files of outputs being written right now, and refuses every output
/// after it (its temporary is not made, or not renamed into place: an I/O error). For a signal
/// handler (SIGINT, SIGTERM) of a program about to exit: the targets keep their old content, and
/// no temporary is left behind by a write that goes on until the program has exited.
pub fn remove_pending_outputs() {
    let mut pending = PENDING.lock().unwrap_or_else(|e| e.into_inner());
    ENDING.store(true, std::sync::atomic::Ordering::SeqCst);
    for p in std::mem::take(&mut *pending) {
        let _ = std::fs::remove_file(p);
    }
}

/// Writes `path` atomically with `write`, which gets a buffered writer: the content goes to a
/// temporary file in the same folder, renamed into place only when `write` succeeded and the data
/// is on disk. A target that exists and is not a regular file (a device, a folder) is refused; a
/// replaced file keeps its permissions. What the library writes goes through here; tools built on
/// it can use it for their own outputs.
///
/// ```
/// let path = std::env::temp_dir().join(format!("svdag-atomic-doc-{}.txt", std::process::id()));
/// svdag_core::write_atomically(&path, |w| w.write_all(b"whole or nothing"))?;
/// assert_eq!(std::fs::read(&path).unwrap(), b"whole or nothing");
/// assert!(svdag_core::write_atomically("/dev/null", |w| w.write_all(b"x")).is_err());
/// # std::fs::remove_file(&path).ok();
/// # Ok::<(), svdag_core::Error>(())
/// ```
pub fn write_atomically(
    path: impl AsRef<Path>,
    write: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
) -> Result<()> {
    let mut files = AtomicFiles::new();
    files.write(path.as_ref(), write)?;
    files.commit()
}

/// A written temporary waiting to be renamed onto its target.
struct Pending {
    file: Temp,
    target: PathBuf,
    /// The target's permissions, when it existed.
    permissions: Option<std::fs::Permissions>,
}

/// A temporary file: unnamed (Linux `O_TMPFILE`) until it is linked, or named and registered.
enum Temp {
    #[cfg(target_os = "linux")]
    Unnamed(File),
    Named(PathBuf),
}

impl Temp {
    /// A name for the final rename (linking an unnamed temporary into the folder).
    fn name(&mut self, dir: &Path, target: &Path) -> std::io::Result<PathBuf> {
        match self {
            #[cfg(target_os = "linux")]
            Temp::Unnamed(file) => {
                use std::os::fd::AsRawFd;
                let name = unique_name(dir, target);
                let fd_path = format!("/proc/self/fd/{}", file.as_raw_fd());
                while_listed(|pending| {
                    rustix::fs::linkat(
                        rustix::fs::CWD,
                        fd_path.as_str(),
                        rustix::fs::CWD,
                        &name,
                        rustix::fs::AtFlags::SYMLINK_FOLLOW,
                    )?;
                    pending.push(name.clone());
                    Ok(())
                })?;
                *self = Temp::Named(name.clone());
                Ok(name)
            }
            Temp::Named(p) => {
                // (Named from the start off Linux: the folder and target named it already.)
                let _ = (dir, target);
                Ok(p.clone())
            }
        }
    }

    fn discard(self) {
        #[cfg_attr(not(target_os = "linux"), allow(irrefutable_let_patterns))]
        if let Temp::Named(p) = self {
            let _ = std::fs::remove_file(&p);
            unregister(&p);
        }
    }
}

fn unique_name(dir: &Path, target: &Path) -> PathBuf {
    use std::sync::atomic::{AtomicU64, Ordering};
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let name = target.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    let nanos = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.subsec_nanos());
    dir.join(format!(".{name}.{}-{n}-{nanos:08x}.tmp", std::process::id()))
}

/// A set of files written to temporaries and renamed into place together by [`commit`](Self::commit);
/// dropped uncommitted, it removes them all and leaves the targets as they were.
#[derive(Default)]
pub(crate) struct AtomicFiles {
    pending: Vec<Pending>,
}

impl AtomicFiles {
    /// An empty set.
    pub(crate) fn new() -> Self {
        Self::default()
    }

    /// Writes one file's content to a temporary file in the target's folder.
    pub(crate) fn write(
        &mut self,
        path: &Path,
        write: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
    ) -> Result<()> {
        let io = |e| Error::io(path, e);
        let dir = match path.parent() {
            Some(p) if !p.as_os_str().is_empty() => p,
            _ => Path::new("."),
        };
        if !dir.is_dir() {
            let e = std::io::Error::new(
                std::io::ErrorKind::NotFound,
                format!("the folder {} does not exist", dir.display()),
            );
            return Err(io(e));
        }
        let permissions = match std::fs::metadata(path) {
            Ok(m) if !m.is_file() => return Err(Error::NotARegularFile { path: path.to_owned() }),
            Ok(m) => Some(m.permissions()),
            Err(_) => None,
        };
        let (file, temp) = create_temp(dir, path).map_err(io)?;
        let mut w = BufWriter::with_capacity(1 << 20, file);
        let written = write(&mut w).and_then(|()| w.flush());
        let file = match written.and_then(|()| w.into_inner().map_err(|e| e.into_error())) {
            Ok(f) => f,
            Err(e) => {
                temp.discard();
                return Err(io(e));
            }
        };
        if let Err(e) = file.sync_all() {
            temp.discard();
            return Err(io(e));
        }
        self.pending.push(Pending { file: temp, target: path.to_owned(), permissions });
        Ok(())
    }

    /// Renames every temporary into place. If anything fails, the targets renamed so far get their
    /// old files back (or are removed when there were none), so the set appears whole or not at all.
    pub(crate) fn commit(mut self) -> Result<()> {
        let pending = std::mem::take(&mut self.pending);
        // With several files, old ones are kept aside (a hard link) until all are in place, so that
        // a failure half way can restore them; one file needs nothing, its rename is atomic.
        let several = pending.len() > 1;
        let mut done: Vec<(PathBuf, Option<PathBuf>)> = Vec::new();
        let mut rest = pending.into_iter();
        let mut failure = None;
        for mut p in rest.by_ref() {
            let dir = p.target.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new(".")).to_owned();
            let step = (|| -> std::io::Result<Option<PathBuf>> {
                let name = p.file.name(&dir, &p.target)?;
                if let Some(perm) = &p.permissions {
                    std::fs::set_permissions(&name, perm.clone())?;
                }
                let backup = if several && p.permissions.is_some() {
                    let b = unique_name(&dir, &p.target);
                    while_listed(|pending| {
                        std::fs::hard_link(&p.target, &b)?;
                        pending.push(b.clone());
                        Ok(())
                    })?;
                    Some(b)
                } else {
                    None
                };
                let renamed = while_listed(|pending| {
                    std::fs::rename(&name, &p.target)?;
                    pending.retain(|q| *q != name);
                    Ok(())
                });
                if let Err(e) = renamed {
                    if let Some(b) = &backup {
                        let _ = std::fs::remove_file(b);
                        unregister(b);
                    }
                    return Err(e);
                }
                Ok(backup)
            })();
            match step {
                Ok(backup) => done.push((p.target.clone(), backup)),
                Err(e) => {
                    failure = Some(Error::io(&p.target, e));
                    p.file.discard();
                    break;
                }
            }
        }
        if let Some(err) = failure {
            for p in rest {
                p.file.discard();
            }
            for (target, backup) in done {
                match backup {
                    Some(b) => {
                        let _ = std::fs::rename(&b, &target);
                        unregister(&b);
                    }
                    None => {
                        let _ = std::fs::remove_file(&target);
                    }
                }
            }
            return Err(err);
        }
        for (_, backup) in done {
            if let Some(b) = backup {
                let _ = std::fs::remove_file(&b);
                unregister(&b);
            }
        }
        Ok(())
    }
}

impl Drop for AtomicFiles {
    fn drop(&mut self) {
        for p in self.pending.drain(..) {
            p.file.discard();
        }
    }
}

/// A temporary file in `dir` for `target`: unnamed where the system allows it.
fn create_temp(dir: &Path, target: &Path) -> std::io::Result<(File, Temp)> {
    #[cfg(target_os = "linux")]
    {
        use rustix::fs::{Mode, OFlags};
        let flags = OFlags::TMPFILE | OFlags::WRONLY | OFlags::CLOEXEC;
        // The usual mode of a new file (the umask applies).
        if let Ok(fd) = rustix::fs::open(dir, flags, Mode::from_raw_mode(0o666)) {
            let file = File::from(fd);
            return Ok((file.try_clone()?, Temp::Unnamed(file)));
        }
    }
    let name = unique_name(dir, target);
    let file = while_listed(|pending| {
        let file = std::fs::OpenOptions::new().write(true).create_new(true).open(&name)?;
        pending.push(name.clone());
        Ok(file)
    })?;
    Ok((file, Temp::Named(name)))
}

#[cfg(all(test, unix))]
mod tests {
    use super::*;

    #[test]
    fn a_parallel_read_gives_the_file_or_its_bytes_up_to_where_it_ends() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("big.bin");
        // Two and a half chunks of a pattern that shows any misplaced chunk.
        let bytes: Vec<u8> = (0..20u32 << 20).map(|i| (i.wrapping_mul(2_654_435_761) >> 13) as u8).collect();
        std::fs::write(&path, &bytes).unwrap();
        let file = File::open(&path).unwrap();
        assert!(read_in_parallel(&file, bytes.len() as u64).unwrap() == bytes);
        // A file shorter than the length asked for (one that shrank after it was measured).
        assert!(read_in_parallel(&file, bytes.len() as u64 + (9 << 20)).unwrap() == bytes);
        assert!(read_in_parallel(&file, 3).unwrap() == bytes[..3]);
    }
}
