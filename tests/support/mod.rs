//! Helpers shared by the replay, figure and sweep tests: shipped scenarios, their rows, scratch
//! directories and running the binary.

#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use coaxsim::scenario::{run, Row, Scenario};

/// A scenario shipped under `scripts/scenarios/`.
pub fn scenario(name: &str) -> Scenario {
    Scenario::load(&shipped(name)).unwrap()
}

/// The path of a scenario shipped under `scripts/scenarios/`.
pub fn shipped(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scripts/scenarios")
        .join(name)
}

/// Every output row of a scenario.
pub fn rows(sc: &Scenario) -> Vec<Row> {
    let mut out = Vec::new();
    run(sc, |r| out.push(*r));
    out
}

/// A scratch directory of this test process, removed when it goes out of scope unless the
/// test is failing (then it stays for a look).
#[derive(Debug)]
pub struct Scratch(PathBuf);

impl std::ops::Deref for Scratch {
    type Target = Path;
    fn deref(&self) -> &Path {
        &self.0
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        if !std::thread::panicking() {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }
}

/// A fresh scratch directory for this test process (`coaxsim-test-PID-name` in the system's
/// temporary directory).
pub fn tmp(name: &str) -> Scratch {
    let d = std::env::temp_dir().join(format!("coaxsim-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    Scratch(d)
}

/// Runs the `coaxsim` binary with `args` and asserts that it succeeds (showing its stderr if
/// not).
pub fn coaxsim_ok<I, S>(args: I) -> Output
where
    I: IntoIterator<Item = S>,
    S: AsRef<std::ffi::OsStr>,
{
    let out = Command::new(env!("CARGO_BIN_EXE_coaxsim"))
        .args(args)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}
