//! Scenario replay: a documented TOML timeline (`format`), checked on load (`load`), run in fixed
//! steps as fast as possible (`run`), for one vehicle or a swarm (`swarm`), and summarised
//! (`metrics`).

pub mod bench;
pub mod format;
pub mod load;
mod lockstep;
pub mod metrics;
pub mod replay;
pub mod run;
pub mod subject;
pub mod swarm;
pub mod timeline;

pub use format::ScenarioError;
pub use load::Scenario;
pub use run::{run, run_observed, Row};
