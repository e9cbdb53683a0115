//! Build script: records the git commit the binary is built from, for `coaxsim --version`
//! ("unknown" outside a git checkout, e.g. in a container build without `.git`). It is written
//! to a file only the binary includes, so a new commit rebuilds the binary, not the library.

use std::process::Command;

fn main() {
    let commit = Command::new("git")
        .args(["rev-parse", "--short=12", "HEAD"])
        .output()
        .ok()
        .filter(|o| o.status.success())
        .and_then(|o| String::from_utf8(o.stdout).ok())
        .map(|s| s.trim().to_string())
        .filter(|s| !s.is_empty())
        .unwrap_or_else(|| "unknown".to_string());
    let out = std::env::var("OUT_DIR").expect("cargo sets OUT_DIR");
    let path = std::path::Path::new(&out).join("commit.txt");
    if std::fs::read_to_string(&path).ok().as_deref() != Some(commit.as_str()) {
        std::fs::write(&path, &commit).expect("OUT_DIR is writable");
    }
    // A new commit or checkout changes HEAD or the ref it names.
    println!("cargo:rerun-if-changed=.git/HEAD");
    println!("cargo:rerun-if-changed=.git/refs/heads");
    println!("cargo:rerun-if-changed=.git/packed-refs");
    println!("cargo:rerun-if-changed=build.rs");
}
