//! `coaxsim thrust`: the thesis's thrust figures (Figs 4.12–4.15) from the parameters — thrust
//! against rotor speed for the ideal disc models (eqs 3.19, 3.21), the test-stand regression
//! (eq 3.22) and the corrected model of eq 3.25 in both readings, with the hover and 18 N points
//! — and the step response of the printed system-identification transfer function (eq 4.4).
//!
//! Writes `DIR/thrust_curves.csv`, `DIR/thrust_points.csv`, `DIR/tf_step.csv` and, with
//! `--plot`, `DIR/thrust.png`.

use std::fmt::Write as _;
use std::path::PathBuf;

use anyhow::{Context, Result};
use coaxsim::model::sysid;
use coaxsim::model::thrust::ThrustCurves;
use coaxsim::model::Params;
use coaxsim::record::plot_thrust;

use super::out::outln;

/// Options of `coaxsim thrust`.
#[derive(clap::Args, Debug)]
pub struct ThrustArgs {
    /// Output directory (created if missing).
    #[arg(long, default_value = "out/thrust")]
    pub out: PathBuf,
    /// Also draw `thrust.png`.
    #[arg(long)]
    pub plot: bool,
    /// Highest rotor speed of the curves, rpm.
    #[arg(long, default_value_t = 6500.0)]
    pub max_rpm: f64,
    /// Step-response length of eq 4.4, s (default 1e6 s, about 12 days: its right-half-plane
    /// poles grow by e only every 4 days, with a period of about 18 minutes).
    #[arg(long, default_value_t = 1e6)]
    pub tf_seconds: f64,
}

/// The operating points marked: (name, thrust N).
fn points(p: &Params) -> [(&'static str, f64); 2] {
    [("hover", p.hover_thrust()), ("18 N", 18.0)]
}

/// Runs the command.
pub fn run(args: &ThrustArgs, p: &Params) -> Result<()> {
    if !(args.max_rpm.is_finite() && (100.0..=50_000.0).contains(&args.max_rpm)) {
        anyhow::bail!("--max-rpm {}: expected 100 to 50000", args.max_rpm);
    }
    if !(args.tf_seconds.is_finite() && (1.0..=1e7).contains(&args.tf_seconds)) {
        anyhow::bail!("--tf-seconds {}: expected 1 to 1e7", args.tf_seconds);
    }
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    let c = ThrustCurves::new(p);
    let mut curves = String::from(
        "rpm,ideal_single_n,ideal_coax_n,regression_n,corrected_pair_n,corrected_single_n\n",
    );
    let n = 500;
    for i in 0..=n {
        let w = args.max_rpm * i as f64 / n as f64;
        writeln!(
            curves,
            "{w},{},{},{},{},{}",
            c.ideal_single(w),
            c.ideal_coax(w),
            c.regression(w),
            c.corrected_pair(w),
            c.corrected_single(w)
        )?;
    }
    let mut pts = String::from("point,thrust_n,rpm_pair,rpm_single\n");
    let marked: Vec<(String, f64, f64, f64)> = points(p)
        .iter()
        .map(|(name, f)| {
            (
                name.to_string(),
                *f,
                c.rpm_for(*f, true),
                c.rpm_for(*f, false),
            )
        })
        .collect();
    for (name, f, a, b) in &marked {
        writeln!(pts, "{name},{f},{a:.0},{b:.0}")?;
    }
    let hover_rpm = marked[0].2;
    // RK4 at 0.25 s resolves the fastest pole (5.4 s); ~10,000 samples, 10 per slow period at most.
    let every = (args.tf_seconds / 10_000.0).clamp(0.25, 100.0);
    let step = sysid::step_response(hover_rpm, args.tf_seconds, 0.25, every);
    let mut tf = String::from("t_s,thrust_n\n");
    for (t, y) in &step {
        writeln!(tf, "{t},{y}")?;
    }
    let write = |name: &str, text: &str| -> Result<PathBuf> {
        let path = args.out.join(name);
        std::fs::write(&path, text).with_context(|| format!("writing {}", path.display()))?;
        Ok(path)
    };
    let mut files = vec![
        write("thrust_curves.csv", &curves)?,
        write("thrust_points.csv", &pts)?,
        write("tf_step.csv", &tf)?,
    ];
    if args.plot {
        let path = args.out.join("thrust.png");
        plot_thrust::draw(&path, p, args.max_rpm, &step, hover_rpm)?;
        files.push(path);
    }
    for (name, f, a, b) in &marked {
        outln!("{name} ({f:.3} N): {a:.0} rpm (eq 3.25, our reading: C on the pair), {b:.0} rpm (F1 of eq 3.25 as the total)");
    }
    let poles = sysid::poles();
    let fmt = |z: &nalgebra::Complex<f64>| {
        if z.im.abs() < 1e-15 {
            format!("{:.4e}", z.re)
        } else {
            format!("{:.4e}{:+.4e}i", z.re, z.im)
        }
    };
    let unstable = poles.iter().filter(|z| z.re > 0.0).count();
    outln!(
        "eq 4.4 as printed: poles {}; {unstable} in the right half plane ({}); DC gain {:.4e} N/rpm",
        poles.iter().map(fmt).collect::<Vec<_>>().join(", "),
        if unstable > 0 { "unstable" } else { "stable" },
        sysid::dc_gain()
    );
    let last = step.last().copied().unwrap_or((0.0, 0.0));
    outln!(
        "eq 4.4 step of {hover_rpm:.0} rpm: {:.3e} N after {:.0} s (a stable model would settle at {:.2} N)",
        last.1,
        last.0,
        sysid::dc_gain() * hover_rpm
    );
    for f in files {
        outln!("wrote {}", f.display());
    }
    Ok(())
}
