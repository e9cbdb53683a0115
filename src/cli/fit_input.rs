//! Reading the recordings of `coaxsim fit` and making room for its outputs, with the file named
//! in every error.

use std::path::Path;

use anyhow::{Context, Result};
use coaxsim::fit::Table;

/// Reads a recording's text, naming the file in the error.
pub fn read(path: &Path) -> Result<String> {
    std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))
}

/// Parses a recording, naming the file in the error.
pub fn parse<'a>(path: &Path, text: &'a str) -> Result<Table<'a>> {
    Table::parse(text).with_context(|| path.display().to_string())
}

/// Creates the directory an output file goes into.
pub fn create_parent(path: &Path) -> Result<()> {
    match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => {
            std::fs::create_dir_all(d).with_context(|| format!("creating {}", d.display()))
        }
        _ => Ok(()),
    }
}
