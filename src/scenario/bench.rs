//! The reference scenario for replay benchmarks: 60 s of 6-DOF flight at dt = 1 ms with realistic
//! actuators, state feedback, two setpoint changes and seeded turbulence.

/// Scenario text (TOML).
pub const SCENARIO_60S: &str = r#"
name = "bench60"
model = "6dof"
actuators = "realistic"
end_time = 60.0
seed = 7
turbulence = 0.5
[[event]]
at = 0.0
setpoint = [0.0, 0.0, -5.0]
[[event]]
at = 20.0
setpoint = [4.0, 3.0, -6.0]
[[event]]
at = 40.0
setpoint = [0.0, 0.0, -5.0]
"#;

/// The thesis's Fig 4.1 scenario as shipped (`scripts/scenarios/thesis_fig4_1.toml`): planar
/// model, state feedback from rest to 8 m North and 7 m up, 20 s at dt = 1 ms, rows at 100 Hz.
pub const THESIS_FIG4_1: &str = include_str!("../../scripts/scenarios/thesis_fig4_1.toml");
