//! The `coaxsim` binary's commands, run as a user would.

use std::process::Command;

fn coaxsim() -> Command {
    Command::new(env!("CARGO_BIN_EXE_coaxsim"))
}

#[test]
fn params_prints_the_embedded_file() {
    let out = coaxsim().arg("params").output().unwrap();
    assert!(out.status.success());
    assert_eq!(
        String::from_utf8(out.stdout).unwrap(),
        coaxsim::model::params::DEFAULT_TOML
    );
}

#[test]
fn a_bad_params_file_is_refused_with_key_and_reason() {
    let dir = std::env::temp_dir().join(format!("coaxsim-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("bad.toml");
    let text =
        coaxsim::model::params::DEFAULT_TOML.replace("thrust_arm = 0.14", "thrust_arm = 7.0");
    std::fs::write(&path, text).unwrap();
    let out = coaxsim()
        .arg("--params")
        .arg(&path)
        .arg("params")
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("vehicle.thrust_arm") && err.contains("out of range"),
        "{err}"
    );
    let out = coaxsim()
        .args(["--params", "/nonexistent/x.toml", "params"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("x.toml"));
}
