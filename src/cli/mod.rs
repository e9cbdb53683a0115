//! Subcommands of the `coaxsim` binary.

pub mod ardupilot_params;
pub mod bench;
pub mod bench_jitter;
pub mod bench_live;
pub mod bench_sitl;
pub mod fit;
pub mod fit_input;
pub mod fit_tf;
pub mod fit_thrust;
pub mod gains;
pub mod out;
pub mod params_reference;
pub mod read_timeout;
pub mod replay;
pub mod replay_swarm;
pub mod run;
pub mod run_sitl;
pub mod stats;
pub mod sweep;
pub mod thrust;
pub mod view;
pub mod web_access;
