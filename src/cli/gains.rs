//! `coaxsim gains`: the linear model, ranks, the gain and the eigenvalues it really gives.

use super::out::outln;
use anyhow::{bail, Result};
use coaxsim::control::analysis::{pole_error, rank};
use coaxsim::control::gains::{
    closed_loop_eigenvalues, knv_design, linear_model, lqr_design, resolve, thesis_output_matrix,
    thesis_printed,
};
use coaxsim::control::{Gain, GainSpec};
use coaxsim::model::Params;
use nalgebra::{Complex, DMatrix};
use serde_json::json;

/// Options of `coaxsim gains`.
#[derive(clap::Args, Debug)]
pub struct GainsArgs {
    /// Gain preset: computed (block design from the parameters' poles), thesis-printed, thesis-matlab.
    #[arg(long, default_value = "computed")]
    pub preset: String,
    /// Six real closed-loop poles for a full-system robust (KNV) placement, e.g. -1.5,-1.6,-1.7,-1.8,-1.9,-2.0.
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true, num_args = 1)]
    pub poles: Option<Vec<f64>>,
    /// LQR instead: diagonal Q (6 values) then R (2 values), e.g. 1,1,1,1,1,1,1,1.
    #[arg(long, value_delimiter = ',', num_args = 1)]
    pub lqr: Option<Vec<f64>>,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
}

fn rows(m: &DMatrix<f64>) -> Vec<Vec<f64>> {
    (0..m.nrows())
        .map(|i| m.row(i).iter().cloned().collect())
        .collect()
}

fn gain_rows(k: &Gain) -> Vec<Vec<f64>> {
    (0..2).map(|i| k.row(i).iter().cloned().collect()).collect()
}

fn pairs(e: &[Complex<f64>]) -> Vec<[f64; 2]> {
    e.iter().map(|c| [c.re, c.im]).collect()
}

fn fmt_eigs(e: &[Complex<f64>]) -> String {
    e.iter()
        .map(|c| {
            if c.im.abs() < 1e-12 {
                format!("{:.6}", c.re)
            } else {
                format!("{:.6}{:+.6}j", c.re, c.im)
            }
        })
        .collect::<Vec<_>>()
        .join(", ")
}

/// Runs the command.
pub fn run(args: &GainsArgs, p: &Params) -> Result<()> {
    let lin = linear_model(p);
    let mut extra = serde_json::Map::new();
    let (label, k) = if let Some(poles) = &args.poles {
        if poles.len() != 6 {
            bail!("--poles needs 6 values, got {}", poles.len());
        }
        let (k, pl) = knv_design(&lin, poles)?;
        extra.insert("eigvec_cond".into(), json!(pl.eigvec_cond));
        extra.insert("knv_sweeps".into(), json!(pl.sweeps));
        extra.insert("requested_poles".into(), json!(poles));
        ("knv", k)
    } else if let Some(w) = &args.lqr {
        if w.len() != 8 || w.iter().any(|v| !(v.is_finite() && *v > 0.0)) {
            bail!("--lqr needs 8 positive values: Q diagonal (6) then R diagonal (2)");
        }
        let (k, sol) = lqr_design(&lin, p, w[..6].try_into()?, w[6..].try_into()?)?;
        extra.insert("riccati_residual".into(), json!(sol.residual));
        extra.insert("P".into(), json!(rows(&sol.p)));
        ("lqr", k)
    } else {
        let Some(spec) = GainSpec::preset(&args.preset) else {
            bail!(
                "unknown preset `{}` (computed, thesis-printed, thesis-matlab)",
                args.preset
            );
        };
        if spec == GainSpec::Computed && p.controller.design == coaxsim::model::Design::Poles {
            let mut poles: Vec<f64> = p.controller.poles_xtheta.to_vec();
            poles.extend(p.controller.poles_y);
            extra.insert("requested_poles".into(), json!(poles));
        }
        (args.preset.as_str(), resolve(&spec, p)?)
    };
    let eig = closed_loop_eigenvalues(&lin, &k);
    let tk = thesis_printed();
    let teig = closed_loop_eigenvalues(&lin, &tk);
    if args.json {
        let mut obj = json!({
            "gain": label,
            "A": rows(&lin.a), "B": rows(&lin.b), "K": gain_rows(&k),
            "eigenvalues": pairs(&eig),
            "ctrb_rank": lin.ctrb_rank, "obsv_rank": lin.obsv_rank,
            "obsv_rank_thesis_c": lin.obsv_rank_thesis_c,
            "C_thesis": rows(&thesis_output_matrix()),
            "thesis_K": gain_rows(&tk), "thesis_K_eigenvalues": pairs(&teig),
        });
        obj.as_object_mut().unwrap().extend(extra);
        outln!("{obj}");
        return Ok(());
    }
    outln!("Planar model linearised at hover (states x, xdot, y, ydot, theta, thetadot; inputs Ft, psi)");
    outln!("A =\n{:.6}", lin.a);
    outln!("B =\n{:.6}", lin.b);
    outln!(
        "rank ctrb(A, B) = {}   rank obsv(A, I) = {}   rank obsv(A, C of eq 3.14: y1 = x + theta, y2 = y) = {}",
        lin.ctrb_rank,
        lin.obsv_rank,
        lin.obsv_rank_thesis_c
    );
    outln!("K ({label}) =\n{:.10}", k);
    outln!("closed-loop eigenvalues eig(A - B K): {}", fmt_eigs(&eig));
    if let Some(v) = extra.get("requested_poles") {
        let poles: Vec<f64> = serde_json::from_value(v.clone())?;
        outln!(
            "largest distance to the requested poles: {:.3e}",
            pole_error(&eig, &poles)
        );
    }
    for (key, v) in &extra {
        if key != "P" && key != "requested_poles" {
            outln!("{key}: {v}");
        }
    }
    outln!("thesis's printed (rounded) K gives: {}", fmt_eigs(&teig));
    let _ = rank(&lin.a);
    Ok(())
}
