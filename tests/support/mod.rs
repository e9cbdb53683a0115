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

/// A fresh scratch directory for this test process.
pub fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("coaxsim-test-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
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
