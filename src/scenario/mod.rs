//! Scenario replay: a documented TOML timeline (`format`), checked on load (`load`), run in fixed
//! steps as fast as possible (`run`), and summarised (`metrics`).

pub mod bench;
pub mod format;
pub mod load;
pub mod metrics;
pub mod run;

pub use format::ScenarioError;
pub use load::Scenario;
pub use run::{run, Row};
