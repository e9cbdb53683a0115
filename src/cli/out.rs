//! Standard output for the subcommands, and how errors reach the user.
//!
//! Everything printed on stdout goes through [`print`], which returns the write error instead
//! of panicking as `println!` does; a closed pipe (`coaxsim params | head -1`) then ends the
//! command quietly with exit code 0, as Unix tools do ([`is_broken_pipe`]).

use std::io::{self, Write};

/// Writes `text` and a newline to stdout (unless `text` already ends in one) and flushes.
pub fn print(text: &str) -> io::Result<()> {
    let mut out = io::stdout().lock();
    out.write_all(text.as_bytes())?;
    if !text.ends_with('\n') {
        out.write_all(b"\n")?;
    }
    out.flush()
}

/// `println!` that returns a closed pipe as an error (`?`) instead of panicking.
macro_rules! outln {
    ($($arg:tt)*) => {
        $crate::cli::out::print(&format!($($arg)*))?
    };
}
pub(crate) use outln;

/// Whether the error (or any error in its chain) is a write to a closed pipe.
pub fn is_broken_pipe(e: &anyhow::Error) -> bool {
    e.chain().any(|c| {
        c.downcast_ref::<io::Error>()
            .is_some_and(|io| io.kind() == io::ErrorKind::BrokenPipe)
    })
}

/// The error and its causes on one line, outermost first, joined by `: ` (each cause's own
/// line breaks folded), with causes that repeat their parent's text left out.
pub fn one_line(e: &anyhow::Error) -> String {
    let mut parts: Vec<String> = Vec::new();
    for c in e.chain() {
        let s = c
            .to_string()
            .split_whitespace()
            .collect::<Vec<_>>()
            .join(" ");
        if parts.last().is_some_and(|p| p.ends_with(&s)) {
            continue;
        }
        parts.push(s);
    }
    parts.join(": ")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chain_is_one_line() {
        let e = anyhow::anyhow!("parameter `vehicle.mass` = -1 is out of range\n[0.1, 20] (kg)")
            .context("neg.toml");
        assert_eq!(
            one_line(&e),
            "neg.toml: parameter `vehicle.mass` = -1 is out of range [0.1, 20] (kg)"
        );
    }

    #[test]
    fn broken_pipe_is_recognised_through_context() {
        let e = anyhow::Error::from(io::Error::from(io::ErrorKind::BrokenPipe)).context("stdout");
        assert!(is_broken_pipe(&e));
        assert!(!is_broken_pipe(&anyhow::anyhow!("other")));
    }
}
