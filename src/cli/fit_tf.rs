//! `coaxsim fit tf FILE.csv --input rpm --output thrust`: transfer functions of several orders
//! fitted to a uniformly sampled recording and compared on estimation and validation data, as
//! the thesis's Table 4.1; the chosen model printed in eq 4.4's form.

use std::path::PathBuf;

use anyhow::{Context, Result};
use coaxsim::fit::tfest::{estimate, TfEstimate};
use coaxsim::fit::{fit_percent, Order};
use coaxsim::fit::{FitError, TransferFunction};
use coaxsim::record::plot_fit::{self, TfCurves};
use nalgebra::Complex;
use serde_json::json;

use super::out::outln;

/// Options of `coaxsim fit tf`.
#[derive(clap::Args, Debug)]
pub struct TfArgs {
    /// The estimation recording: CSV with a header naming `t` (s, uniformly sampled) and the
    /// input and output columns.
    pub file: PathBuf,
    /// The input column.
    #[arg(long, default_value = "rpm")]
    pub input: String,
    /// The output column.
    #[arg(long, default_value = "thrust")]
    pub output: String,
    /// Orders to fit, POLES:ZEROS separated by commas (default: Table 4.1's).
    #[arg(long, default_value = "1:0,1:1,2:2,3:2,3:3,4:4,5:4,5:5,6:6,7:7")]
    pub orders: String,
    /// Validation recording (same columns, its own sample time), simulated from rest.
    #[arg(long, value_name = "FILE.csv", conflicts_with = "split")]
    pub validate: Option<PathBuf>,
    /// Estimate on the first FRACTION of the file and validate on the rest (the model is run
    /// over the whole record, so the rest starts from the state the first part left).
    #[arg(long, value_name = "FRACTION")]
    pub split: Option<f64>,
    /// Print one JSON line instead of the table.
    #[arg(long)]
    pub json: bool,
    /// Draw the data against each model's output, the chosen model's poles and zeros (PNG).
    #[arg(long, value_name = "FILE.png")]
    pub plot: Option<PathBuf>,
}

/// A recording's input and output, and its sample time.
pub struct Series {
    /// Sample time, s.
    pub dt: f64,
    /// The input column.
    pub u: Vec<f64>,
    /// The output column.
    pub y: Vec<f64>,
}

fn load(path: &std::path::Path, input: &str, output: &str) -> Result<Series> {
    let text = super::fit_input::read(path)?;
    let table = super::fit_input::parse(path, &text)?;
    let name = || path.display().to_string();
    let dt = table
        .column("t")
        .and_then(|t| t.sample_time())
        .with_context(name)?;
    let mut u = table.column(input).with_context(name)?;
    if input == "rpm" {
        u = u
            .at_least(0.0, "rotor speeds are rpm ≥ 0")
            .with_context(name)?;
    }
    let u = u.values;
    let y = table.column(output).with_context(name)?.values;
    Ok(Series { dt, u, y })
}

/// One row of the table: the estimate and its validation fit.
pub struct Row {
    /// The estimate.
    pub est: TfEstimate,
    /// Validation fit, %, when there is validation data.
    pub validation_fit: Option<f64>,
    /// The model's output on the estimation data and on the validation data.
    pub outputs: (Vec<f64>, Option<Vec<f64>>),
}

/// Runs the command.
pub fn run(args: &TfArgs) -> Result<()> {
    let orders = Order::parse_list(&args.orders).context("--orders")?;
    let all = load(&args.file, &args.input, &args.output)?;
    let (est, val, split_at) = match (&args.validate, args.split) {
        (Some(v), _) => (all, Some(load(v, &args.input, &args.output)?), None),
        (None, Some(f)) => {
            if !(f.is_finite() && f > 0.0 && f < 1.0) {
                return Err(FitError::Argument(format!(
                    "--split {f}: expected a fraction between 0 and 1"
                ))
                .into());
            }
            let k = (all.u.len() as f64 * f).round() as usize;
            let first = Series {
                dt: all.dt,
                u: all.u[..k].to_vec(),
                y: all.y[..k].to_vec(),
            };
            (first, Some(all), Some(k))
        }
        (None, None) => (all, None, None),
    };
    let mut rows = Vec::new();
    for o in &orders {
        let e = estimate(&est.u, &est.y, est.dt, *o)
            .with_context(|| format!("{} ({o})", args.file.display()))?;
        let on_est = e.tf.simulate(&est.u, est.dt);
        let (validation_fit, on_val) = match &val {
            None => (None, None),
            Some(v) => {
                let yhat = e.tf.simulate(&v.u, v.dt);
                let k = split_at.unwrap_or(0);
                (Some(fit_percent(&v.y[k..], &yhat[k..])), Some(yhat))
            }
        };
        rows.push(Row {
            est: e,
            validation_fit,
            outputs: (on_est, on_val),
        });
    }
    let chosen = choose(&rows);
    if let Some(path) = &args.plot {
        super::fit_input::create_parent(path)?;
        let curves: Vec<TfCurves> = rows
            .iter()
            .map(|r| TfCurves {
                order: r.est.order,
                on_estimation: &r.outputs.0,
                on_validation: r.outputs.1.as_deref(),
            })
            .collect();
        let validation = val
            .as_ref()
            .map(|v| (&v.y[..], v.dt, split_at.unwrap_or(0)));
        plot_fit::draw_tf(
            path,
            (&est.y, est.dt),
            validation,
            &curves,
            (chosen, &rows[chosen].est.tf),
        )?;
    }
    if args.json {
        let models: Vec<_> = rows.iter().map(model_json).collect();
        outln!(
            "{}",
            json!({"sample_time_s": est.dt, "samples": est.u.len(), "models": models, "chosen": chosen})
        );
        return Ok(());
    }
    outln!(
        "{} samples every {} s from {}; {}",
        est.u.len(),
        est.dt,
        args.file.display(),
        match (&args.validate, split_at) {
            (Some(v), _) => format!("validated on {}", v.display()),
            (None, Some(k)) => format!(
                "validated on samples {} to {} of the same file",
                k + 1,
                val.as_ref().map_or(0, |v| v.u.len())
            ),
            (None, None) => "no validation data (use --validate or --split)".into(),
        }
    );
    outln!(
        "{:<18} {:>14} {:>15}  {:<8} {}",
        "transfer function",
        "estimate fit",
        "validation fit",
        "stable",
        "minimum phase"
    );
    for r in &rows {
        outln!(
            "{:<18} {:>12.1} % {:>15}  {:<8} {}",
            r.est.order.to_string(),
            r.est.estimation_fit,
            r.validation_fit
                .map_or("—".to_string(), |v| format!("{v:.1} %")),
            yes_no(r.est.tf.is_stable()),
            yes_no(r.est.tf.is_minimum_phase())
        );
    }
    let r = &rows[chosen];
    outln!(
        "\nchosen: {} (the best {} fit; more coefficients must gain more than {PARSIMONY} points)",
        r.est.order,
        if r.validation_fit.is_some() {
            "validation"
        } else {
            "estimation"
        }
    );
    outln!("{}", eq_form(&r.est.tf));
    let tf = &r.est.tf;
    let (p, z) = (tf.poles(), tf.zeros());
    outln!("poles: {}", list(&p));
    outln!(
        "zeros: {}",
        if z.is_empty() {
            "none".into()
        } else {
            list(&z)
        }
    );
    let rhp = |v: &[Complex<f64>]| v.iter().filter(|c| c.re >= 0.0).count();
    outln!(
        "DC gain {:.4e} ({} per {}); {}; {}",
        tf.dc_gain(),
        args.output,
        args.input,
        if tf.is_stable() {
            "stable".to_string()
        } else {
            format!(
                "UNSTABLE: {} pole(s) in the closed right half plane",
                rhp(&p)
            )
        },
        if tf.is_minimum_phase() {
            "minimum phase".to_string()
        } else {
            format!(
                "NON-MINIMUM PHASE: {} zero(s) in the closed right half plane",
                rhp(&z)
            )
        }
    );
    if let Some(path) = &args.plot {
        outln!("wrote {}", path.display());
    }
    Ok(())
}

/// Fit gain, percentage points, below which a model with more coefficients is not preferred.
const PARSIMONY: f64 = 0.1;

/// The row with the best validation fit (estimation fit without validation data); a model with
/// more coefficients must beat a smaller one by more than [`PARSIMONY`] points.
fn choose(rows: &[Row]) -> usize {
    let score = |r: &Row| r.validation_fit.unwrap_or(r.est.estimation_fit);
    let mut best: Option<usize> = None;
    for (i, r) in rows.iter().enumerate() {
        let s = score(r);
        if !s.is_finite() {
            continue;
        }
        best = match best {
            None => Some(i),
            Some(b) => {
                let (sb, pb, pi) = (
                    score(&rows[b]),
                    rows[b].est.order.parameters(),
                    r.est.order.parameters(),
                );
                let better = if pi > pb {
                    s > sb + PARSIMONY
                } else if pi < pb {
                    s >= sb - PARSIMONY
                } else {
                    s > sb
                };
                Some(if better { i } else { b })
            }
        };
    }
    best.unwrap_or(0)
}

fn yes_no(b: bool) -> &'static str {
    if b {
        "yes"
    } else {
        "NO"
    }
}

fn complex(z: &Complex<f64>) -> String {
    if z.im == 0.0 {
        format!("{:.4e}", z.re)
    } else {
        format!("{:.4e}{:+.4e}i", z.re, z.im)
    }
}

fn list(v: &[Complex<f64>]) -> String {
    v.iter().map(complex).collect::<Vec<_>>().join(", ")
}

/// A polynomial in s, highest power first, as `3.668e-4 s^4 + … + 1.7e-12`.
fn poly(c: &[f64]) -> String {
    let n = c.len() - 1;
    let mut s = String::new();
    for (i, v) in c.iter().enumerate() {
        let p = n - i;
        let mag = if p > 0 && *v == 1.0 {
            String::new()
        } else {
            format!("{:.4e}", v.abs())
        };
        let term = match p {
            0 => mag,
            1 => format!("{mag} s").trim().to_string(),
            _ => format!("{mag} s^{p}").trim().to_string(),
        };
        if i == 0 {
            if *v < 0.0 {
                s.push('-');
            }
        } else {
            s.push_str(if *v < 0.0 { " - " } else { " + " });
        }
        s.push_str(&term);
    }
    s
}

/// The model as eq 4.4 prints it: numerator over denominator.
pub fn eq_form(tf: &TransferFunction) -> String {
    let (a, b) = (poly(&tf.num), poly(&tf.den));
    let w = a.len().max(b.len());
    format!(
        "        {a:^w$}\nH(s) = {}\n        {b:^w$}",
        "-".repeat(w + 2)
    )
}

fn model_json(r: &Row) -> serde_json::Value {
    let c = |v: Vec<Complex<f64>>| v.iter().map(|z| [z.re, z.im]).collect::<Vec<_>>();
    let tf = &r.est.tf;
    json!({
        "poles": r.est.order.poles,
        "zeros": r.est.order.zeros,
        "num": tf.num,
        "den": tf.den,
        "estimation_fit": r.est.estimation_fit,
        "validation_fit": r.validation_fit,
        "pole_values": c(tf.poles()),
        "zero_values": c(tf.zeros()),
        "dc_gain": tf.dc_gain(),
        "stable": tf.is_stable(),
        "minimum_phase": tf.is_minimum_phase(),
    })
}
