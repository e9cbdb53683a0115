//! `coaxsim view DIR`: recorded telemetry (the CSVs `coaxsim replay` writes) in the view in
//! the browser, with a time slider, play/pause and speed.

use std::path::PathBuf;

use anyhow::Result;

/// Options of `coaxsim view`.
#[derive(clap::Args, Debug)]
pub struct ViewArgs {
    /// A replay's output directory (`telemetry.csv`, or a swarm's `vehicle_NNN.csv`), or one CSV.
    pub dir: PathBuf,
    /// Where to serve the page (port 0 picks a free one; the log says which).
    #[arg(long, value_name = "ADDR:PORT", default_value = "127.0.0.1:8080")]
    pub web: String,
}

/// Serves the page for `args.dir` until SIGINT or SIGTERM.
pub async fn run(args: &ViewArgs) -> Result<()> {
    let json = coaxsim::web::replay::load(&args.dir)?;
    let listener = super::run::bind_web(&args.web, 0)?;
    let source = coaxsim::web::Source::Replay(std::sync::Arc::new(json));
    coaxsim::web::serve(
        listener,
        source,
        coaxsim::web::Access::default(),
        super::run::shutdown_signal(),
    )
    .await?;
    Ok(())
}
