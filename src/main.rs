//! The `coaxsim` command line.
//!
//! Exit codes: 0 success (also when stdout is a closed pipe), 2 a user error (printed as one
//! line on stderr, never with a backtrace), 3 a replay whose state became non-finite, 101 a
//! bug (a panic, with its backtrace when `RUST_BACKTRACE` asks for one).

#![forbid(unsafe_code)]

use std::io::IsTerminal;
use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};
use coaxsim::model::{params::DEFAULT_TOML, Params};

mod bench;
mod cli;

/// The version and the git commit the binary was built from (see build.rs).
const VERSION: &str = concat!(
    env!("CARGO_PKG_VERSION"),
    " (commit ",
    include_str!(concat!(env!("OUT_DIR"), "/commit.txt")),
    ")"
);

#[derive(Parser)]
#[command(
    name = "coaxsim",
    version = VERSION,
    about = "Thrust-vector coaxial UAV simulator and MAVLink vehicle"
)]
struct Cli {
    /// Vehicle parameter file (TOML); the embedded CoaxUAV v2 parameters when absent. For
    /// `replay` it replaces the scenario's base parameters (its `set` overrides still apply).
    #[arg(long, global = true, value_name = "FILE")]
    params: Option<PathBuf>,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run the daemon: the vehicle in real time as a MAVLink vehicle (the main job).
    Run(cli::run::RunArgs),
    /// Measure: ns per RK4 step, replay and daemon real-time factors, telemetry timing (use --release).
    Bench(bench::BenchArgs),
    /// Disturbance-recovery envelopes: critical force/torque against duration, per controller.
    Sweep(cli::sweep::SweepArgs),
    /// Print the parameter file in force (the embedded default, or the validated --params file).
    Params {
        /// Print the parameter reference instead (Markdown: every key's unit, range, default,
        /// meaning, MAVLink and ArduPilot names), as docs/parameters.md holds it.
        #[arg(long)]
        reference: bool,
    },
    /// Print A, B, ranks, a gain K and the closed-loop eigenvalues it gives.
    Gains(cli::gains::GainsArgs),
    /// Run a scenario file, or fly a recorded flight (FLIGHT.tlog) again, as fast as possible;
    /// write telemetry CSV, a summary and plots.
    Replay(cli::replay::ReplayArgs),
    /// Thrust against rotor speed (thesis Figs 4.12-4.15) and the step response of eq 4.4.
    Thrust(cli::thrust::ThrustArgs),
    /// Fit the thrust model or transfer functions to a test-stand recording (CSV).
    #[command(subcommand)]
    Fit(cli::fit::FitCommand),
    /// The ArduCopter parameter file for flying this vehicle through SITL, derived from it.
    ArdupilotParams(cli::ardupilot_params::ArdupilotParamsArgs),
    /// Watch a replay's telemetry in the browser: 3-D scene, strip charts, time slider.
    View(cli::view::ViewArgs),
}

/// Reads and validates a parameter file: the embedded default when `path` is `None`.
fn load_params(path: &Option<PathBuf>) -> Result<(Params, String)> {
    match path {
        None => Ok((Params::default(), DEFAULT_TOML.to_string())),
        Some(p) => {
            let text = std::fs::read_to_string(p).with_context(|| format!("{}", p.display()))?;
            let params = Params::from_toml(&text).with_context(|| format!("{}", p.display()))?;
            Ok((params, text))
        }
    }
}

/// Colour in the log only on a terminal, and never when `NO_COLOR` is set (no-color.org).
fn log_in_colour() -> bool {
    std::io::stderr().is_terminal() && std::env::var_os("NO_COLOR").is_none_or(|v| v.is_empty())
}

/// A command-line error from clap in one line (`error: …`, the usage hint dropped), as every
/// other user error is printed; help and version are printed as clap prints them.
fn parse_args() -> Result<Cli, ExitCode> {
    use clap::error::ErrorKind;
    match Cli::try_parse() {
        Ok(cli) => Ok(cli),
        Err(e)
            if matches!(
                e.kind(),
                ErrorKind::DisplayHelp
                    | ErrorKind::DisplayVersion
                    | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand
            ) =>
        {
            e.exit()
        }
        Err(e) => {
            let text = e.render().to_string();
            let line: Vec<&str> = text
                .lines()
                .map(str::trim)
                .filter(|l| !l.is_empty() && !l.starts_with("For more information"))
                .collect();
            eprintln!("{}", line.join(" "));
            Err(ExitCode::from(2))
        }
    }
}

fn main() -> ExitCode {
    let cli = match parse_args() {
        Ok(cli) => cli,
        Err(code) => return code,
    };
    tracing_subscriber::fmt()
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env()
                .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("info")),
        )
        .with_ansi(log_in_colour())
        .with_writer(std::io::stderr)
        .init();
    match dispatch(cli) {
        Ok(code) => ExitCode::from(code),
        Err(e) if cli::out::is_broken_pipe(&e) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {}", cli::out::one_line(&e));
            ExitCode::from(2)
        }
    }
}

/// Runs the subcommand; returns the exit code.
fn dispatch(cli: Cli) -> Result<u8> {
    match cli.command {
        Command::Run(args) => {
            let (p, _) = load_params(&cli.params)?;
            let rt = tokio::runtime::Builder::new_multi_thread()
                .worker_threads(2)
                .enable_all()
                .build()?;
            rt.block_on(cli::run::run(&args, p))?;
        }
        Command::Params { reference: true } => {
            cli::out::print(&cli::params_reference::reference())?;
        }
        Command::Params { reference: false } => {
            let (_, text) = load_params(&cli.params)?;
            cli::out::print(&text)?;
        }
        Command::Gains(args) => {
            let (p, _) = load_params(&cli.params)?;
            cli::gains::run(&args, &p)?;
        }
        Command::Bench(args) => {
            if cli.params.is_some() {
                anyhow::bail!(
                    "bench measures the embedded default vehicle: --params is not used by it"
                );
            }
            bench::run_bench(&args)?
        }
        Command::Sweep(args) => {
            let (p, _) = load_params(&cli.params)?;
            cli::sweep::run_sweep(&args, p, cli.params.is_some())?;
        }
        Command::Replay(args) => {
            let base = match &cli.params {
                None => None,
                Some(_) => Some(load_params(&cli.params)?.0),
            };
            return cli::replay::run_replay(&args, base);
        }
        Command::Thrust(args) => {
            let (p, _) = load_params(&cli.params)?;
            cli::thrust::run(&args, &p)?;
        }
        Command::Fit(cmd) => {
            let (p, text) = load_params(&cli.params)?;
            cli::fit::run(&cmd, &p, &text)?;
        }
        Command::ArdupilotParams(args) => {
            let (p, _) = load_params(&cli.params)?;
            let source = cli.params.as_ref().map_or_else(
                || "the embedded default vehicle (params/coaxuav_v2.toml)".to_string(),
                |f| f.display().to_string(),
            );
            cli::ardupilot_params::run(&args, &p, &source)?;
        }
        Command::View(args) => {
            if cli.params.is_some() {
                anyhow::bail!("view shows recorded telemetry: --params is not used by it");
            }
            let rt = tokio::runtime::Builder::new_current_thread()
                .enable_all()
                .build()?;
            rt.block_on(cli::view::run(&args))?;
        }
    }
    Ok(0)
}
