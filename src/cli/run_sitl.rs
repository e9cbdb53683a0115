//! `coaxsim run --sitl ardupilot`: the options that only SITL pairing reads, checked, and the
//! physics socket ArduPilot's JSON backend talks to.

use anyhow::{bail, Context, Result};
use coaxsim::daemon::SitlSetup;
use coaxsim::model::Params;
use coaxsim::sim::port::Pacing;
use coaxsim::sitl::{ChannelMap, StepSize};

/// The options of `coaxsim run` for SITL pairing.
#[derive(clap::Args, Debug)]
pub struct SitlArgs {
    /// Be the physics engine of ArduPilot SITL (`ardupilot`: the JSON backend, CoaxCopter frame).
    #[arg(long, value_enum, value_name = "KIND")]
    pub sitl: Option<SitlKind>,
    /// SITL physics UDP port (default 9002 + 10·instance).
    #[arg(long)]
    pub sitl_port: Option<u16>,
    /// Fixed SITL step, s (default: 1/frame_rate of each packet, clamped to 0.2–10 ms).
    #[arg(long)]
    pub dt: Option<f64>,
    /// SITL channel map: roll servo, pitch servo, upper motor, lower motor (1-based).
    #[arg(long, value_delimiter = ',', num_args = 1, default_value = "1,2,5,6")]
    pub sitl_channels: Vec<usize>,
    /// Reverse the roll servo channel in SITL mode.
    #[arg(long)]
    pub sitl_reverse_roll: bool,
    /// Reverse the pitch servo channel in SITL mode.
    #[arg(long)]
    pub sitl_reverse_pitch: bool,
}

/// `--sitl`: the autopilot whose SITL drives the physics.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum SitlKind {
    /// ArduPilot's JSON physics backend.
    Ardupilot,
}

/// Refuses the flags only SITL pairing reads when `--sitl` is not given.
pub fn refuse_sitl_flags_without_sitl(args: &SitlArgs) -> Result<()> {
    if args.sitl.is_some() {
        return Ok(());
    }
    let given = [
        ("--sitl-port", args.sitl_port.is_some()),
        ("--dt", args.dt.is_some()),
        ("--sitl-channels", args.sitl_channels != [1, 2, 5, 6]),
        ("--sitl-reverse-roll", args.sitl_reverse_roll),
        ("--sitl-reverse-pitch", args.sitl_reverse_pitch),
    ];
    match given.iter().find(|(_, g)| *g) {
        Some((flag, _)) => bail!("{flag} is for SITL pairing: add --sitl ardupilot"),
        None => Ok(()),
    }
}

/// The SITL physics socket, bound, with the options checked.
pub fn sitl_setup(
    args: &SitlArgs,
    params: &Params,
    shift: u16,
    pacing: Pacing,
) -> Result<SitlSetup> {
    let (port, step, map) = sitl_options(args, params, shift)?;
    let socket = std::net::UdpSocket::bind(("0.0.0.0", port)).map_err(|e| {
        anyhow::anyhow!(
            "cannot bind the SITL physics port udp:0.0.0.0:{port}: {e} (is another physics backend running?)"
        )
    })?;
    tracing::info!(
        "SITL physics on udp:0.0.0.0:{port}: start ArduCopter with --model JSON:127.0.0.1 and FRAME_CLASS 9"
    );
    Ok(SitlSetup {
        socket,
        map,
        step,
        no_time_sync: pacing == Pacing::Fast,
    })
}

/// The SITL port, step size and channel map from the options, checked.
pub fn sitl_options(
    args: &SitlArgs,
    params: &Params,
    shift: u16,
) -> Result<(u16, StepSize, ChannelMap)> {
    let port = match args.sitl_port {
        Some(p) => p,
        None => 9002u16.checked_add(shift).context("--instance too large")?,
    };
    let step = match args.dt {
        None => StepSize::FrameRate,
        Some(dt) if dt.is_finite() && (1e-5..=0.02).contains(&dt) => StepSize::Fixed(dt),
        Some(dt) => bail!("--dt {dt}: expected 1e-5 to 0.02 s"),
    };
    let mut map = ChannelMap::coax(params);
    match args.sitl_channels.as_slice() {
        [r, p, u, l] if [r, p, u, l].iter().all(|c| (1..=32).contains(*c)) => {
            (map.roll_ch, map.pitch_ch, map.upper_ch, map.lower_ch) = (*r, *p, *u, *l);
        }
        other => {
            bail!("--sitl-channels {other:?}: four channels 1..32 (roll, pitch, upper, lower)")
        }
    }
    if args.sitl_reverse_roll {
        map.servo_sign[0] = -1.0;
    }
    if args.sitl_reverse_pitch {
        map.servo_sign[1] = -1.0;
    }
    Ok((port, step, map))
}
