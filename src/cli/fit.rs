//! `coaxsim fit`: the thesis's fitting method as a tool — from a test-stand recording to the
//! thrust model's coefficients and a parameter file (`fit thrust`), to transfer functions from
//! rotor speed to thrust compared as in Table 4.1 (`fit tf`), and the example recordings made
//! by the simulator (`fit example-data`).

use std::path::PathBuf;

use anyhow::{Context, Result};
use coaxsim::fit::synth;
use coaxsim::model::Params;

use super::fit_tf::TfArgs;
use super::fit_thrust::ThrustFitArgs;
use super::out::outln;

/// The fits.
#[derive(clap::Subcommand, Debug)]
pub enum FitCommand {
    /// Thrust (and torque) against rotor speed: eq 3.22's regression, eq 3.25's C and D, k_q.
    Thrust(ThrustFitArgs),
    /// Transfer functions from one column to another (rotor speed → thrust), as Table 4.1.
    Tf(TfArgs),
    /// Write the example recordings (made by the simulator) into a directory.
    ExampleData {
        /// Output directory (created if missing).
        #[arg(default_value = "out/fit")]
        dir: PathBuf,
    },
}

/// The example recordings: (file name, text), made by the simulator from the embedded vehicle
/// and eq 4.4, as shipped in `scripts/fit_data/`.
pub fn example_data() -> Vec<(&'static str, String)> {
    let p = Params::default();
    vec![
        (
            "thrust_stand.csv",
            synth::thrust_stand(&p, (500.0, 4500.0), 41, (0.05, 0.0005), 1),
        ),
        (
            "tf_estimation.csv",
            synth::eq_4_4_sweep_csv((1e-4, 0.04), 30_000.0, 2.0, 0.01, 2),
        ),
        (
            "tf_validation.csv",
            synth::eq_4_4_sweep_csv((2e-4, 0.03), 20_000.0, 2.0, 0.01, 3),
        ),
    ]
}

/// Runs `coaxsim fit …` with the parameters in force `p` and their TOML text.
pub fn run(cmd: &FitCommand, p: &Params, params_text: &str) -> Result<()> {
    match cmd {
        FitCommand::Thrust(args) => super::fit_thrust::run(args, p, params_text),
        FitCommand::Tf(args) => super::fit_tf::run(args),
        FitCommand::ExampleData { dir } => {
            std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
            for (name, text) in example_data() {
                let path = dir.join(name);
                std::fs::write(&path, text)
                    .with_context(|| format!("writing {}", path.display()))?;
                outln!("wrote {}", path.display());
            }
            Ok(())
        }
    }
}
