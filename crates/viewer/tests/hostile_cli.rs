//! The binary under hostile conditions: closed pipes, signals during a write, outputs onto
//! devices, unbounded options and error messages that repeat themselves.

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn svdag() -> Command {
    Command::new(env!("CARGO_BIN_EXE_svdag"))
}

fn fixture(rel: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/fixtures").join(rel).display().to_string()
}

fn listing(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> =
        std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    v.sort();
    v
}

#[test]
fn a_closed_stdout_ends_quietly() {
    for args in [vec!["stats", "-d", "6"], vec!["verify", "-d", "6"]] {
        let mut child = svdag().args(&args).arg("-q").stdout(Stdio::piped()).stderr(Stdio::piped()).spawn().unwrap();
        // Read one line (or none), then close the pipe, as `| head -1` does.
        let mut first = String::new();
        BufReader::new(child.stdout.take().unwrap()).read_line(&mut first).unwrap();
        let out = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!err.contains("panicked") && !err.contains("Broken pipe"), "{args:?}: {err}");
        assert!(out.status.success(), "{args:?}: {}", out.status);
    }
}

#[test]
fn unbounded_options_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("o.png").display().to_string();
    for args in [
        vec!["render", "-d", "5", "--cpu", "--ao-samples", "4000000000", "-o", &out],
        vec!["render", "-d", "5", "--timings", "--frames", "100000", "-o", &out],
        vec!["render", "-d", "5", "--cpu", "--size", "0x5", "-o", &out],
    ] {
        let o = svdag().args(&args).output().unwrap();
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", String::from_utf8_lossy(&o.stderr));
    }
    // An image larger than the budget allows is refused before anything is reserved.
    let o = svdag()
        .args(["render", "-d", "5", "--cpu", "--size", "16384x16384", "-o", &out])
        .env("SVDAG_MEMORY_BUDGET_MB", "512")
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && err.contains("image pixels") && err.contains("SVDAG_MEMORY_BUDGET_MB"), "{err}");
    assert!(listing(dir.path()).is_empty());
    // A budget that is not a number is refused, not passed over.
    let o = svdag()
        .args(["render", "-d", "5", "--cpu", "-o", &out])
        .env("SVDAG_MEMORY_BUDGET_MB", "lots")
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && err.contains("SVDAG_MEMORY_BUDGET_MB=\"lots\" is not a whole number"), "{err}");
    assert!(listing(dir.path()).is_empty());
    // A degenerate camera.
    let o =
        svdag().args(["render", "-d", "5", "--cpu", "--camera", "0,0,2,0,0,0,0,0,1,45", "-o", &out]).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("degenerate camera"));
}

#[test]
fn outputs_onto_devices_are_refused_and_messages_say_things_once() {
    // /dev/null itself, through a name with the right extension.
    let dir = tempfile::tempdir().unwrap();
    #[cfg(unix)]
    {
        let link = dir.path().join("null.svdag");
        std::os::unix::fs::symlink("/dev/null", &link).unwrap();
        let o = svdag().args(["build", &fixture("models/bunny.obj"), "-d", "5", "-o"]).arg(&link).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success() && err.contains("not a regular file"), "{err}");
        assert!(!std::fs::metadata("/dev/null").unwrap().is_file());
    }
    // A missing input: the OS message once.
    let o = svdag().args(["stats", "/nonexistent/x.obj"]).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(err.matches("os error 2").count(), 1, "{err}");
    // A missing output folder: named, not the temporary.
    let target = dir.path().join("no/such/out.svdag");
    let o = svdag().args(["build", &fixture("models/bunny.obj"), "-d", "5", "-o"]).arg(&target).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("no/such/out.svdag:") && err.contains("does not exist") && !err.contains(".out.svdag."),
        "{err}"
    );
}

/// Starts a build that writes `target` for a while, signals it once its write has started, and
/// returns its exit status.
fn interrupt_build(target: &Path, signal: &str) -> std::process::ExitStatus {
    // Spot at 2048³ as an SVO: a write of tens of MB after a second of building.
    let mut child = svdag()
        .args(["build", "-d", "11", "--structure", "svo", "-q", "-o"])
        .arg(target)
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let start = Instant::now();
    std::thread::sleep(Duration::from_millis(900));
    let status = Command::new("kill").args([signal, &child.id().to_string()]).status().unwrap();
    assert!(status.success());
    let code = child.wait().unwrap();
    assert!(start.elapsed() < Duration::from_secs(60));
    code
}

#[test]
fn signals_during_a_write_leave_the_old_file_and_nothing_else() {
    let dir = tempfile::tempdir().unwrap();
    let target: PathBuf = dir.path().join("out.svdag");
    std::fs::write(&target, b"the old content").unwrap();
    for signal in ["-INT", "-TERM", "-KILL"] {
        let status = interrupt_build(&target, signal);
        let now = listing(dir.path());
        let content = std::fs::read(&target).unwrap();
        if content != b"the old content" {
            // The file was renamed into place before the signal came (which may still have
            // ended the program before it exited): then it is whole and valid.
            use std::os::unix::process::ExitStatusExt;
            let by_the_signal = status.code() == Some(130) || status.signal().is_some();
            assert!(status.success() || by_the_signal, "{signal}: changed, and failed otherwise: {status:?}");
            svdag_core::SvdagFile::load(&target).expect("a finished file is whole");
            std::fs::write(&target, b"the old content").unwrap();
        } else {
            assert!(!status.success(), "{signal}: interrupted, so not a success");
        }
        assert_eq!(now, vec!["out.svdag"], "{signal}: nothing else left");
    }
}
