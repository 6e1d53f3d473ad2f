//! Running the `twin` binary from a test under a watchdog, shared by the CLI tests
//! (`#[path = "cli_common/mod.rs"] mod cli_common;`): a run still going after `limit` is killed and
//! fails the test, so an endless run cannot hang the suite.

use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Runs `twin args`; returns (exit code, stdout, stderr). Panics after `limit`.
pub fn run_twin(args: &[&str], limit: Duration) -> (i32, String, String) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_twin"))
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn twin");
    let t0 = Instant::now();
    loop {
        if child.try_wait().expect("wait").is_some() {
            let out = child.wait_with_output().expect("output");
            return (
                out.status.code().unwrap_or(-1),
                String::from_utf8_lossy(&out.stdout).to_string(),
                String::from_utf8_lossy(&out.stderr).to_string(),
            );
        }
        if t0.elapsed() > limit {
            let _ = child.kill();
            panic!("twin {args:?} still running after {limit:?}");
        }
        std::thread::sleep(Duration::from_millis(10));
    }
}

/// The standard scenario files (`scenarios/*.ron`), sorted.
#[allow(dead_code)] // not every test that shares this module lists the scenarios
pub fn scenario_files() -> Vec<std::path::PathBuf> {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios");
    let mut files: Vec<_> = std::fs::read_dir(dir)
        .expect("scenarios")
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|e| e == "ron"))
        .collect();
    files.sort();
    files
}
