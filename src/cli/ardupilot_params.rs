//! `coaxsim ardupilot-params`: the ArduCopter parameter file for the vehicle in force, derived
//! from its parameters (see `coaxsim::sitl::tune` for the method).

use std::path::PathBuf;

use anyhow::{Context, Result};
use coaxsim::model::Params;
use coaxsim::sitl::{parm, tune};

use super::out::outln;

/// Options of `coaxsim ardupilot-params`.
#[derive(clap::Args, Debug)]
pub struct ArdupilotParamsArgs {
    /// Write the file here instead of printing it (e.g. params/ardupilot_coax.parm).
    #[arg(long, value_name = "FILE.parm")]
    pub out: Option<PathBuf>,
}

/// Prints (or writes) the parameter file; `source` names the vehicle file.
pub fn run(args: &ArdupilotParamsArgs, p: &Params, source: &str) -> Result<()> {
    let t = tune::derive(p);
    let text = parm::parm_file(p, &t, source);
    match &args.out {
        None => super::out::print(&text)?,
        Some(path) => {
            std::fs::write(path, &text).with_context(|| format!("{}", path.display()))?;
            let (wc, pm, gm) = t.yaw_margins;
            outln!(
                "wrote {}: MOT_THST_HOVER {:.3}, ATC_RAT_YAW_P {} (crossover {wc:.1} rad/s, phase margin {pm:.1} deg, gain margin {gm:.2})",
                path.display(),
                t.hover_throttle,
                t.yaw.p
            );
        }
    }
    Ok(())
}
