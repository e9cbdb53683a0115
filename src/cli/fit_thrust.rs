//! `coaxsim fit thrust FILE.csv`: thrust and torque against rotor speed (thesis section 3.3).
//! Prints the coefficients with their standard errors and 95 % intervals and the residuals, or
//! one JSON line; writes a parameter file with the fitted keys and the figure's panels.

use std::path::PathBuf;

use anyhow::{Context, Result};
use coaxsim::fit::thrust::{fit, ThrustFit};
use coaxsim::fit::{Coefficient, Residuals, ThrustData};
use coaxsim::model::Params;
use coaxsim::record::plot_fit;
use serde_json::json;

use super::out::outln;

/// Options of `coaxsim fit thrust`.
#[derive(clap::Args, Debug)]
pub struct ThrustFitArgs {
    /// The recording: CSV with a header naming `rpm` (rpm, both rotors) and `thrust` (N, the
    /// pair's total), optionally `torque` (N·m, one rotor) and `t` (s); `#` lines are comments.
    pub file: PathBuf,
    /// Also fit the regression with a linear term, F = a₂·ω² + a₁·ω.
    #[arg(long)]
    pub linear: bool,
    /// Print one JSON line instead of the table.
    #[arg(long)]
    pub json: bool,
    /// Write a parameter file: the parameters in force with the fitted keys replaced.
    #[arg(long, value_name = "FILE.toml")]
    pub out: Option<PathBuf>,
    /// Draw the measured points, the regression, the corrected model and the residuals (PNG).
    #[arg(long, value_name = "FILE.png")]
    pub plot: Option<PathBuf>,
}

/// Runs the command.
pub fn run(args: &ThrustFitArgs, p: &Params, params_text: &str) -> Result<()> {
    let text = super::fit_input::read(&args.file)?;
    let table = super::fit_input::parse(&args.file, &text)?;
    let data = ThrustData::from_table(&table).with_context(|| args.file.display().to_string())?;
    let f = fit(&data, p, args.linear).with_context(|| args.file.display().to_string())?;
    let source = args.file.display().to_string();
    for path in args.out.iter().chain(&args.plot) {
        super::fit_input::create_parent(path)?;
    }
    if let Some(out) = &args.out {
        let toml = fitted_params(params_text, &f, &source)?;
        Params::from_toml(&toml).with_context(|| {
            format!(
                "the fitted values do not make a valid parameter file ({})",
                out.display()
            )
        })?;
        std::fs::write(out, toml).with_context(|| format!("writing {}", out.display()))?;
    }
    if let Some(path) = &args.plot {
        plot_fit::draw_thrust(path, &data, &f, p)?;
    }
    if args.json {
        outln!("{}", json_line(&f));
    } else {
        print_table(&f, &source, p)?;
        for path in args.out.iter().chain(&args.plot) {
            outln!("wrote {}", path.display());
        }
    }
    Ok(())
}

/// The `--json` line. Its top level is one model, the one that flies (eq 3.25 as the
/// simulator reads it): `F = thrust_quadratic_n_per_rpm2·ω² + thrust_linear_n_per_rpm·ω`, with
/// `thrust_quadratic_n_per_rpm2` = C·k, its residuals and R². Eq 3.22's regression through the
/// origin (a model of its own, which does not pair with D) is nested under `eq3_22`.
fn json_line(f: &ThrustFit) -> serde_json::Value {
    let c = |c: &Coefficient| json!({"value": c.value, "se": c.se, "ci95": [c.ci95.0, c.ci95.1]});
    let r = |r: &Residuals| json!({"mean_abs": r.mean_abs, "max_abs": r.max_abs, "rms": r.rms, "r2": r.r2});
    json!({
        "points": f.points,
        "thrust_quadratic_n_per_rpm2": f.correction.value * f.pair_coefficient,
        "thrust_linear_n_per_rpm": f.linear_term.value,
        "correction": f.correction.value,
        "pair_coefficient_n_per_rpm2": f.pair_coefficient,
        "residual_mean_n": f.model_residuals.mean_abs,
        "residual_max_n": f.model_residuals.max_abs,
        "r2": f.model_residuals.r2,
        "torque_coeff_nm_per_rpm2": f.torque.as_ref().map(|(k, _)| k.value),
        "model": {"correction": c(&f.correction), "linear": c(&f.linear_term), "residuals": r(&f.model_residuals)},
        "eq3_22": {
            "quadratic": c(&f.regression),
            "residuals": r(&f.regression_residuals),
            "with_linear": f.with_linear.as_ref().map(|l| json!({
                "quadratic": c(&l.quadratic), "linear": c(&l.linear), "residuals": r(&l.residuals)})),
        },
        "torque": f.torque.as_ref().map(|(k, res)| json!({"coeff": c(k), "residuals": r(res)})),
    })
}

fn print_table(f: &ThrustFit, source: &str, p: &Params) -> Result<()> {
    let r = &p.rotor;
    outln!(
        "{} points from {source}; rotors ρ {} kg/m³, A {} m², s {} m: ideal pair k = {:.4e} N/rpm² (eq 3.21)",
        f.points, r.air_density, r.disc_area, r.blade_pitch, f.pair_coefficient
    );
    outln!(
        "{:<44} {:>12} {:>11} {:>27}",
        "coefficient",
        "value",
        "std error",
        "95 % interval"
    );
    let row = |name: &str, c: &Coefficient| {
        format!(
            "{name:<44} {:>12.5e} {:>11.2e} [{:>11.5e}, {:>11.5e}]",
            c.value, c.se, c.ci95.0, c.ci95.1
        )
    };
    outln!(
        "{}",
        row("eq 3.22 regression a (F = a·ω²), N/rpm²", &f.regression)
    );
    if let Some(l) = &f.with_linear {
        outln!(
            "{}",
            row("with a linear term a₂ (F = a₂·ω² + a₁·ω)", &l.quadratic)
        );
        outln!("{}", row("                   a₁, N/rpm", &l.linear));
    }
    outln!(
        "{}",
        row("eq 3.25 correction C (on the ideal pair)", &f.correction)
    );
    outln!("{}", row("eq 3.25 linear term D, N/rpm", &f.linear_term));
    if let Some((k, _)) = &f.torque {
        outln!("{}", row("drag torque k_q (one rotor), N·m/rpm²", k));
    }
    outln!(
        "{:<44} {:>12} {:>11} {:>9}",
        "residuals",
        "mean |r|",
        "max |r|",
        "R²"
    );
    let res = |name: &str, r: &Residuals, unit: &str| {
        format!(
            "{name:<44} {:>10.4} {unit} {:>9.4} {unit} {:>9.6}",
            r.mean_abs, r.max_abs, r.r2
        )
    };
    outln!(
        "{}",
        res("eq 3.22 regression", &f.regression_residuals, "N")
    );
    outln!(
        "{}",
        res(
            "eq 3.25 corrected model (what flies)",
            &f.model_residuals,
            "N"
        )
    );
    if let Some((_, rq)) = &f.torque {
        outln!("{}", res("drag torque", rq, "N·m"));
    }
    Ok(())
}

/// The parameter file `text` with `rotor.thrust_correction`, `rotor.thrust_linear` and, when
/// fitted, `rotor.drag_torque_coeff` replaced, each after a comment naming the fit.
pub fn fitted_params(text: &str, f: &ThrustFit, source: &str) -> Result<String> {
    let ci = |c: &Coefficient| format!("95 % interval [{:.6e}, {:.6e}]", c.ci95.0, c.ci95.1);
    let mut keys = vec![
        (
            "thrust_correction",
            f.correction.value,
            format!("eq 3.25's C, {}", ci(&f.correction)),
        ),
        (
            "thrust_linear",
            f.linear_term.value,
            format!("eq 3.25's D, {}", ci(&f.linear_term)),
        ),
    ];
    if let Some((k, _)) = &f.torque {
        keys.push(("drag_torque_coeff", k.value, format!("k_q, {}", ci(k))));
    }
    let mut out = String::with_capacity(text.len() + 512);
    let mut section = "";
    let mut done = Vec::new();
    for line in text.lines() {
        let trimmed = line.trim();
        if trimmed.starts_with('[') {
            section = trimmed;
        }
        let key = trimmed.split('=').next().unwrap_or("").trim();
        match keys
            .iter()
            .find(|(k, _, _)| section == "[rotor]" && *k == key)
        {
            Some((k, v, why)) if trimmed.contains('=') => {
                out.push_str(&format!(
                    "# Fitted by `coaxsim fit thrust {source}` ({} points): {why}.\n{k} = {v:e}\n",
                    f.points
                ));
                done.push(*k);
            }
            _ => {
                out.push_str(line);
                out.push('\n');
            }
        }
    }
    if let Some((k, _, _)) = keys.iter().find(|(k, _, _)| !done.contains(k)) {
        anyhow::bail!("the parameter file has no rotor.{k} line to replace");
    }
    Ok(out)
}
