//! Subcommands of the `coaxsim` binary.

pub mod bench;
pub mod gains;
pub mod replay;
pub mod run;
pub mod sweep;
