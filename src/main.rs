//! The `coaxsim` command line.

use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};
use coaxsim::model::{params::DEFAULT_TOML, Params};

mod cli;

#[derive(Parser)]
#[command(
    name = "coaxsim",
    version,
    about = "Thrust-vector coaxial UAV simulator and MAVLink vehicle"
)]
struct Cli {
    /// Vehicle parameter file (TOML); the embedded CoaxUAV v2 parameters when absent.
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
    Bench(cli::bench::BenchArgs),
    /// Disturbance-recovery envelopes: critical force/torque against duration, per controller.
    Sweep(cli::sweep::SweepArgs),
    /// Print the parameter file in force (the embedded default, or the validated --params file).
    Params,
    /// Print A, B, ranks, a gain K and the closed-loop eigenvalues it gives.
    Gains(cli::gains::GainsArgs),
    /// Run a scenario file as fast as possible; write telemetry CSV, a summary and plots.
    Replay(cli::replay::ReplayArgs),
}

fn load_params(path: &Option<PathBuf>) -> Result<(Params, String)> {
    match path {
        None => Ok((Params::default(), DEFAULT_TOML.to_string())),
        Some(p) => {
            let text =
                std::fs::read_to_string(p).with_context(|| format!("reading {}", p.display()))?;
            let params = Params::from_toml(&text).with_context(|| format!("in {}", p.display()))?;
            Ok((params, text))
        }
    }
}

fn main() -> Result<()> {
    let cli = Cli::parse();
    tracing_subscriber::fmt()
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env()
                .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("info")),
        )
        .with_writer(std::io::stderr)
        .init();
    match cli.command {
        Command::Run(args) => {
            let (p, _) = load_params(&cli.params)?;
            let rt = tokio::runtime::Builder::new_multi_thread()
                .worker_threads(2)
                .enable_all()
                .build()?;
            rt.block_on(cli::run::run(&args, p))?;
        }
        Command::Params => {
            let (_, text) = load_params(&cli.params)?;
            print!("{text}");
        }
        Command::Gains(args) => {
            let (p, _) = load_params(&cli.params)?;
            cli::gains::run(&args, &p)?;
        }
        Command::Bench(args) => cli::bench::run_bench(&args)?,
        Command::Sweep(args) => {
            let (p, _) = load_params(&cli.params)?;
            cli::sweep::run_sweep(&args, p, cli.params.is_some())?;
        }
        Command::Replay(args) => {
            let code = cli::replay::run_replay(&args)?;
            std::process::exit(code);
        }
    }
    Ok(())
}
