//! Subcommands of the `coaxsim` binary.

pub mod ardupilot_params;
pub mod fit;
pub mod fit_input;
pub mod fit_tf;
pub mod fit_thrust;
pub mod gains;
pub mod out;
pub mod params_reference;
pub mod replay;
pub mod replay_flight;
pub mod replay_swarm;
pub mod run;
pub mod run_sitl;
pub mod sweep;
pub mod thrust;
pub mod view;
pub mod web_access;
