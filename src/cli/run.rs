//! `coaxsim run`: the daemon, flying the vehicle in real time as a MAVLink vehicle.

use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use coaxsim::daemon::{self, DaemonConfig};
use coaxsim::link::endpoint::{bind, Endpoint};
use coaxsim::link::missionfile;
use coaxsim::link::modes::{AutopilotKind, Identity};
use coaxsim::model::Params;
use coaxsim::sim::geo::Home;
use coaxsim::sim::stepper::Pacing;

/// Options of `coaxsim run`.
#[derive(clap::Args, Debug)]
pub struct RunArgs {
    /// Extra endpoint (repeatable): tcpin:ADDR:PORT, udpin:ADDR:PORT or udpout:ADDR:PORT.
    #[arg(long = "endpoint", value_name = "SPEC")]
    pub endpoints: Vec<String>,
    /// Do not open the default endpoints (tcpin:0.0.0.0:5760 and udpout:127.0.0.1:14550).
    #[arg(long)]
    pub no_default_endpoints: bool,
    /// Instance number: shifts every default port by 10·N and sets the system id to N+1.
    #[arg(long, short = 'I', default_value_t = 0)]
    pub instance: u16,
    /// System id (default: instance + 1).
    #[arg(long)]
    pub sysid: Option<u8>,
    /// Speed-up over real time (e.g. 2, 10), or `fast` for as fast as possible.
    #[arg(long, default_value = "1")]
    pub speedup: String,
    /// Autopilot presented to ground stations: ardupilot (ArduCopter modes) or generic.
    #[arg(long, default_value = "ardupilot")]
    pub autopilot: String,
    /// Preload a mission: a QGroundControl .plan or a `QGC WPL 110` waypoint file.
    #[arg(long, value_name = "FILE")]
    pub mission: Option<PathBuf>,
}

fn pacing(s: &str) -> Result<Pacing> {
    if s == "fast" {
        return Ok(Pacing::Fast);
    }
    match s.parse::<f64>() {
        Ok(x) if x.is_finite() && x > 0.0 && x <= 1e6 => Ok(Pacing::Speedup(x)),
        _ => bail!("--speedup `{s}`: expected a number in (0, 1e6] or `fast`"),
    }
}

/// Runs the daemon until SIGINT or SIGTERM.
pub async fn run(args: &RunArgs, params: Params) -> Result<()> {
    let autopilot = match args.autopilot.as_str() {
        "ardupilot" | "ardupilotmega" => AutopilotKind::ArduPilot,
        "generic" => AutopilotKind::Generic,
        other => bail!("--autopilot `{other}`: expected ardupilot or generic"),
    };
    let sysid = match args.sysid {
        Some(s) if s == 0 || s == 255 => bail!("--sysid must be 1..254"),
        Some(s) => s,
        None => u8::try_from(args.instance + 1)
            .ok()
            .filter(|s| *s < 255)
            .context("--instance must be 0..253")?,
    };
    let pacing = pacing(&args.speedup)?;
    let shift = args
        .instance
        .checked_mul(10)
        .context("--instance too large")?;
    let mut specs: Vec<Endpoint> = Vec::new();
    if !args.no_default_endpoints {
        specs.push("tcpin:0.0.0.0:5760".parse::<Endpoint>()?.shifted(shift));
        specs.push("udpout:127.0.0.1:14550".parse::<Endpoint>()?.shifted(shift));
    }
    for e in &args.endpoints {
        specs.push(e.parse()?);
    }
    if specs.is_empty() {
        bail!("no endpoints: give --endpoint or drop --no-default-endpoints");
    }
    let s = &params.simulation;
    let home = Home {
        lat_deg: s.home_lat_deg,
        lon_deg: s.home_lon_deg,
        alt_m: s.home_alt_m,
    };
    let mission = match &args.mission {
        None => None,
        Some(path) => {
            let text = std::fs::read_to_string(path)
                .with_context(|| format!("reading {}", path.display()))?;
            Some(missionfile::parse(
                &text,
                &path.display().to_string(),
                &home,
                autopilot,
            )?)
        }
    };
    let mut bound = Vec::new();
    for e in &specs {
        let b = bind(*e).await.map_err(|err| {
            anyhow::anyhow!(
                "{err} (is another coaxsim or ArduPilot SITL using it? try --instance N)"
            )
        })?;
        let addr = b.local_addr().map(|a| a.to_string()).unwrap_or_default();
        match e {
            Endpoint::UdpOut(t) => tracing::info!("endpoint {e}: sending to {t} from {addr}"),
            _ => tracing::info!("endpoint {e}: listening on {addr}"),
        }
        bound.push(b);
    }
    let identity = Identity {
        sysid,
        compid: 1,
        autopilot,
    };
    tracing::info!(
        "coaxsim vehicle: system id {sysid}, autopilot {:?}, dt {} s, pacing {:?}, home {:.6},{:.6} {:.1} m",
        autopilot,
        params.simulation.dt,
        pacing,
        home.lat_deg,
        home.lon_deg,
        home.alt_m
    );
    let cfg = DaemonConfig {
        params,
        identity,
        pacing,
        mission,
    };
    let report = daemon::run(cfg, bound, shutdown_signal()).await?;
    tracing::info!(
        "stopped: simulated {:.3} s in {:.3} s, real-time factor {:.4}, {} steps, {} overruns, {} frames in ({} bad), {} commands acked",
        report.sim_time_s,
        report.wall_time_s,
        report.realtime_factor,
        report.steps,
        report.overruns,
        report.rx_frames,
        report.bad_frames,
        report.commands_acked
    );
    println!("{}", serde_json::to_string(&report)?);
    Ok(())
}

async fn shutdown_signal() {
    #[cfg(unix)]
    {
        use tokio::signal::unix::{signal, SignalKind};
        match signal(SignalKind::terminate()) {
            Ok(mut term) => {
                tokio::select! {
                    _ = tokio::signal::ctrl_c() => {},
                    _ = term.recv() => {},
                }
            }
            Err(_) => {
                let _ = tokio::signal::ctrl_c().await;
            }
        }
    }
    #[cfg(not(unix))]
    {
        let _ = tokio::signal::ctrl_c().await;
    }
}
