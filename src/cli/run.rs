//! `coaxsim run`: the daemon, flying the vehicle in real time as a MAVLink vehicle.

use super::out::outln;
use super::run_sitl::{refuse_sitl_flags_without_sitl, sitl_options, sitl_setup, SitlArgs};
use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use coaxsim::daemon::{self, DaemonConfig};
use coaxsim::link::mission::mission_file;
use coaxsim::link::vehicle::modes::{AutopilotKind, Identity};
use coaxsim::link::wire::endpoint::{bind, group_endpoints, Bound, Endpoint};
use coaxsim::link::wire::signing::{SigningKey, SigningSetup};
use coaxsim::model::Params;
use coaxsim::sim::geo::Home;
use coaxsim::sim::port::Pacing;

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
    #[arg(long, value_enum, default_value_t = AutopilotArg::Ardupilot)]
    pub autopilot: AutopilotArg,
    /// Preload a mission: a QGroundControl .plan or a `QGC WPL 110` waypoint file.
    #[arg(long, value_name = "FILE")]
    pub mission: Option<PathBuf>,
    /// Ground-station link-loss failsafe, s (0 = off): once a GCS heartbeat has been seen, if
    /// every GCS falls silent this long while armed in GUIDED or STABILIZE, hold (LOITER), then land.
    #[arg(long, default_value_t = 5.0)]
    pub gcs_failsafe: f64,
    /// MAVLink 2 signing key, 64 hex digits: sign everything sent, refuse unsigned, wrongly
    /// signed and replayed frames. Visible to other users in `ps`; prefer --signing-key-file.
    #[arg(long, value_name = "HEX", conflicts_with_all = ["signing_key_file", "signing_passphrase"])]
    pub signing_key: Option<String>,
    /// Read the signing key (64 hex digits) from FILE.
    #[arg(long, value_name = "FILE", conflicts_with = "signing_passphrase")]
    pub signing_key_file: Option<PathBuf>,
    /// Signing key derived from a passphrase as MAVProxy does (`signing setup PASSPHRASE`): SHA-256.
    #[arg(long, value_name = "TEXT")]
    pub signing_passphrase: Option<String>,
    /// With signing on, still answer unsigned read-only requests (parameter reads, mission
    /// downloads, TIMESYNC) for telemetry-only observers; unsigned writes stay refused.
    #[arg(long)]
    pub signing_allow_unsigned_read: bool,
    /// Record every MAVLink frame sent and received to FILE (tlog: 8-byte big-endian µs + frame).
    #[arg(long, value_name = "FILE.tlog")]
    pub record: Option<PathBuf>,
    /// Largest --record file, MB: recording stops there, with a log line and a STATUSTEXT.
    #[arg(long, value_name = "MB", default_value_t = coaxsim::daemon::DEFAULT_RECORD_MAX_MB,
          value_parser = clap::value_parser!(u64).range(1..=1_000_000))]
    pub record_max_mb: u64,
    /// Most peers one UDP endpoint sends telemetry to (a peer earns its place with a valid
    /// frame, a verified one with signing; when full, the longest idle is dropped).
    #[arg(long, value_name = "N", default_value_t = coaxsim::link::wire::udp::MAX_UDP_PEERS as u16,
          value_parser = clap::value_parser!(u16).range(1..=10000))]
    pub max_udp_peers: u16,
    /// Vehicles in this daemon, 1..=5000 (system ids from --sysid / instance+1 upward, homes as
    /// the parameter file's `[swarm]` section lays them out: by default 3 m apart toward East).
    /// Up to 250 share the endpoints; each further 250 get every endpoint again at port + 10·g
    /// (group g, system ids restarting), as if they were --instance g. Default: `swarm.vehicles`.
    #[arg(long, value_parser = clap::value_parser!(u16).range(1..=5000))]
    pub vehicles: Option<u16>,
    /// Serve the view in the browser (3-D scene, fleet, strip charts; read-only) on ADDR:PORT;
    /// without a value 127.0.0.1:8080, shifted by 10·instance like the other ports. Port 0
    /// picks a free one (the log says which).
    #[arg(long, value_name = "ADDR:PORT", num_args = 0..=1, default_missing_value = "")]
    pub web: Option<String>,
    /// Let the page command the vehicles (arm, disarm, mode, take-off). With signing on, only
    /// with --web on a loopback address: the page's commands are not signed.
    #[arg(long, requires = "web")]
    pub web_control: bool,
    /// Who may use the view: other origins and host names it accepts, the control token, the
    /// most pages at once.
    #[command(flatten)]
    pub web_access: super::web_access::WebAccessArgs,
    /// SITL pairing (`--sitl ardupilot` and the options only it reads).
    #[command(flatten)]
    pub pairing: SitlArgs,
}

/// `--autopilot`: the autopilot presented to ground stations.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum AutopilotArg {
    /// ArduCopter's modes and parameters (MAV_AUTOPILOT_ARDUPILOTMEGA).
    #[value(alias = "ardupilotmega")]
    Ardupilot,
    /// MAV_AUTOPILOT_GENERIC with standard modes.
    Generic,
}

impl From<AutopilotArg> for AutopilotKind {
    fn from(a: AutopilotArg) -> AutopilotKind {
        match a {
            AutopilotArg::Ardupilot => AutopilotKind::ArduPilot,
            AutopilotArg::Generic => AutopilotKind::Generic,
        }
    }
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
    let autopilot = AutopilotKind::from(args.autopilot);
    let sitl_mode = args.pairing.sitl.is_some();
    refuse_sitl_flags_without_sitl(&args.pairing)?;
    let sysid = system_id(args)?;
    let pacing = pacing(&args.speedup)?;
    if !(args.gcs_failsafe.is_finite() && (0.0..=3600.0).contains(&args.gcs_failsafe)) {
        bail!("--gcs-failsafe: 0 (off) to 3600 s");
    }
    refuse_unsigned_control_off_loopback(args)?;
    let signing = signing(args)?;
    let shift = args
        .instance
        .checked_mul(10)
        .context("--instance too large")?;
    let specs = endpoint_specs(args, shift)?;
    let home = Home::of(&params);
    let mission = load_mission(args, &home, autopilot)?;
    let vehicles = args
        .vehicles
        .map(usize::from)
        .unwrap_or(params.swarm.vehicles);
    if sitl_mode && vehicles != 1 {
        bail!("--vehicles: SITL pairing flies one vehicle per coaxsim (use --instance for more)");
    }
    if sitl_mode {
        // Checked before anything binds, so that a bad option opens no port.
        sitl_options(&args.pairing, &params, shift)?;
    }
    // Bound first: a port in use fails before any other opens.
    let web = match &args.web {
        None => None,
        Some(spec) => {
            let listener = bind_web(spec, shift)?;
            let access = args
                .web_access
                .access(listener.local_addr()?, args.web_control)?;
            Some(daemon::WebSetup {
                listener,
                control: args.web_control,
                access,
            })
        }
    };
    let mut groups = Vec::new();
    for g in 0..daemon::groups_needed(vehicles, sysid) {
        let shifted = group_endpoints(&specs, g).with_context(|| {
            format!("endpoint group {g} of {vehicles} vehicles: port past 65535")
        })?;
        groups.push(bind_group(&shifted, g).await?);
    }
    let sitl = match sitl_mode {
        true => Some(sitl_setup(&args.pairing, &params, shift, pacing)?),
        false => None,
    };
    let identity = Identity {
        sysid,
        compid: 1,
        autopilot,
    };
    log_start(&identity, &params, pacing, vehicles, groups.len());
    let cfg = DaemonConfig {
        signing,
        params,
        identity,
        pacing,
        mission,
        sitl,
        vehicles,
        record: args.record.clone(),
        failsafe_s: args.gcs_failsafe,
        limits: daemon::Limits {
            max_udp_peers: usize::from(args.max_udp_peers),
            record_max_bytes: args.record_max_mb * 1_000_000,
        },
        web,
    };
    let report = daemon::run_grouped(cfg, groups, shutdown_signal()).await?;
    log_report(&report);
    outln!("{}", serde_json::to_string(&report)?);
    Ok(())
}

/// Says what flies: the vehicle, its pacing and home, and the fleet's system ids and groups.
fn log_start(id: &Identity, params: &Params, pacing: Pacing, vehicles: usize, groups: usize) {
    let (sysid, home) = (id.sysid, Home::of(params));
    tracing::info!(
        "coaxsim vehicle: system id {sysid}, autopilot {:?}, dt {} s, pacing {pacing:?}, home {:.6},{:.6} {:.1} m",
        id.autopilot, params.simulation.dt, home.lat_deg, home.lon_deg, home.alt_m
    );
    if vehicles > 1 {
        let per = daemon::group_size(sysid);
        tracing::info!(
            "fleet: {vehicles} vehicles, system ids {sysid}..={} per endpoint group, {groups} group(s)",
            usize::from(sysid) + per.min(vehicles) - 1,
        );
    }
}

/// Refuses `--web-control` with signing unless the view is on loopback: commands from the page
/// are not signed.
fn refuse_unsigned_control_off_loopback(args: &RunArgs) -> Result<()> {
    let keyed = args.signing_key.is_some()
        || args.signing_key_file.is_some()
        || args.signing_passphrase.is_some();
    if let (Some(spec), true, true) = (&args.web, args.web_control, keyed) {
        if !web_addr(spec, 0)?.ip().is_loopback() {
            bail!("--web-control with signing needs --web on a loopback address: commands from the page are not signed, so anyone who can reach the page could command the vehicle");
        }
    }
    Ok(())
}

/// The `--mission` file, parsed (none without the flag).
fn load_mission(
    args: &RunArgs,
    home: &Home,
    autopilot: AutopilotKind,
) -> Result<Option<Vec<mavlink::dialects::ardupilotmega::MISSION_ITEM_INT_DATA>>> {
    let Some(path) = &args.mission else {
        return Ok(None);
    };
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    let name = path.display().to_string();
    Ok(Some(mission_file::parse(&text, &name, home, autopilot)?))
}

/// The system id: `--sysid`, or instance + 1 (+ 101 with SITL pairing).
fn system_id(args: &RunArgs) -> Result<u8> {
    let base_sysid = if args.pairing.sitl.is_some() { 101 } else { 1 };
    match args.sysid {
        Some(s) if s == 0 || s == 255 => bail!("--sysid must be 1..254"),
        Some(s) => Ok(s),
        None => u8::try_from(args.instance + base_sysid)
            .ok()
            .filter(|s| *s < 255)
            .context("--instance too large"),
    }
}

/// MAVLink 2 signing from the key options (none without a key).
fn signing(args: &RunArgs) -> Result<Option<SigningSetup>> {
    let key = match (
        &args.signing_key,
        &args.signing_key_file,
        &args.signing_passphrase,
    ) {
        (Some(hex), _, _) => Some(SigningKey::from_hex(hex).context("--signing-key")?),
        (_, Some(path), _) => Some(SigningKey::from_file(path).context("--signing-key-file")?),
        (_, _, Some(p)) => Some(SigningKey::from_passphrase(p)),
        _ => None,
    };
    if key.is_none() && args.signing_allow_unsigned_read {
        bail!("--signing-allow-unsigned-read needs a key (--signing-key, --signing-key-file or --signing-passphrase)");
    }
    if key.is_some() {
        tracing::info!(
            "MAVLink 2 signing on: unsigned, wrongly signed and replayed frames are refused"
        );
    }
    Ok(key.map(|key| SigningSetup {
        key,
        allow_unsigned_read: args.signing_allow_unsigned_read,
    }))
}

/// The endpoints: the defaults shifted by `shift` (unless turned off), then `--endpoint`s.
fn endpoint_specs(args: &RunArgs, shift: u16) -> Result<Vec<Endpoint>> {
    let mut specs: Vec<Endpoint> = Vec::new();
    if !args.no_default_endpoints {
        if args.pairing.sitl.is_some() {
            // ArduPilot SITL owns 5760/5762/5763 (+10·N) and MAVProxy 14550: the truth goes elsewhere.
            specs.push("tcpin:0.0.0.0:6760".parse::<Endpoint>()?.shifted(shift));
        } else {
            specs.push("tcpin:0.0.0.0:5760".parse::<Endpoint>()?.shifted(shift));
            specs.push("udpout:127.0.0.1:14550".parse::<Endpoint>()?.shifted(shift));
        }
    }
    for e in &args.endpoints {
        specs.push(e.parse()?);
    }
    if specs.is_empty() {
        bail!("no endpoints: give --endpoint or drop --no-default-endpoints");
    }
    Ok(specs)
}

fn log_report(report: &daemon::Report) {
    tracing::info!(
        "stopped: simulated {:.3} s in {:.3} s, real-time factor {:.4}, {} steps, {} overruns, {} frames in ({} bad, {} refused by signing), {} commands acked",
        report.sim_time_s,
        report.wall_time_s,
        report.realtime_factor,
        report.steps,
        report.overruns,
        report.rx_frames,
        report.bad_frames,
        report.refused_unsigned
            + report.refused_bad_signature
            + report.refused_replayed
            + report.refused_future,
        report.commands_acked
    );
}

/// Binds one group's endpoints, saying where each listens or sends.
async fn bind_group(specs: &[Endpoint], g: usize) -> Result<Vec<Bound>> {
    let mut bound = Vec::new();
    for e in specs {
        let b = bind(*e).await.map_err(|err| {
            anyhow::anyhow!(
                "{err} (is another coaxsim or ArduPilot SITL using it? try --instance N)"
            )
        })?;
        let addr = b.local_addr().map(|a| a.to_string()).unwrap_or_default();
        let group = if g > 0 {
            format!(" (vehicle group {g})")
        } else {
            String::new()
        };
        match e {
            Endpoint::UdpOut(t) => {
                tracing::info!("endpoint {e}: sending to {t} from {addr}{group}")
            }
            _ => tracing::info!("endpoint {e}: listening on {addr}{group}"),
        }
        bound.push(b);
    }
    Ok(bound)
}

/// The view's address: `spec` (ADDR:PORT), or 127.0.0.1:8080 + `shift` when empty.
fn web_addr(spec: &str, shift: u16) -> Result<std::net::SocketAddr> {
    if spec.is_empty() {
        let port = 8080u16.checked_add(shift).context("--instance too large")?;
        return Ok(([127, 0, 0, 1], port).into());
    }
    spec.parse()
        .with_context(|| format!("--web `{spec}`: expected ADDR:PORT, e.g. 127.0.0.1:8080"))
}

/// The view's socket: `spec` (ADDR:PORT), or 127.0.0.1:8080 + `shift` when empty; bound, with
/// the address logged.
pub fn bind_web(spec: &str, shift: u16) -> Result<std::net::TcpListener> {
    let addr = web_addr(spec, shift)?;
    let l = std::net::TcpListener::bind(addr)
        .with_context(|| format!("cannot bind the web view on {addr}"))?;
    let at = l.local_addr()?;
    tracing::info!("web view on http://{at}/");
    Ok(l)
}

/// Resolves on SIGINT or SIGTERM.
pub async fn shutdown_signal() {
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
