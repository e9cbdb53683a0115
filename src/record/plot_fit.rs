//! The fits' figures. `draw_thrust`: the thesis's Figs 4.12/4.13 for a recording — measured
//! thrust against rotor speed with eq 3.22's regression and the corrected model of eq 3.25
//! (left), the residuals of both (right). `draw_tf`: Figs 4.14–4.17 — the estimation and
//! validation outputs against every model's, the chosen model's poles and zeros, and the chosen
//! model alone on the validation data.

use std::path::Path;

use nalgebra::Complex;
use plotters::prelude::*;

use super::figure::{linear_chart, render, LinearChart, PALETTE};
use super::plot::{legend, PlotError};
use crate::fit::thrust::ThrustFit;
use crate::fit::{Order, ThrustData, TransferFunction};
use crate::model::Params;

fn line(
    chart: &mut LinearChart,
    pts: Vec<(f64, f64)>,
    colour: RGBColor,
    width: u32,
) -> Result<(), String> {
    chart
        .draw_series(LineSeries::new(pts, colour.stroke_width(width)))
        .map(|_| ())
        .map_err(|e| e.to_string())
}

fn dots(chart: &mut LinearChart, pts: Vec<(f64, f64)>, colour: RGBColor) -> Result<(), String> {
    chart
        .draw_series(pts.into_iter().map(|p| Circle::new(p, 3, colour.filled())))
        .map(|_| ())
        .map_err(|e| e.to_string())
}

/// A range padded by 5 % (and never empty).
fn padded(lo: f64, hi: f64) -> std::ops::Range<f64> {
    let pad = (hi - lo).abs() * 0.05 + 1e-12 * hi.abs().max(1.0);
    (lo - pad)..(hi + pad)
}

fn bounds<'a>(v: impl Iterator<Item = &'a f64>) -> (f64, f64) {
    v.filter(|x| x.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
            (a.min(*x), b.max(*x))
        })
}

/// Draws Figs 4.12/4.13 for `data` and its fit `f` against the rotors of `p`.
pub fn draw_thrust(
    path: &Path,
    data: &ThrustData,
    f: &ThrustFit,
    p: &Params,
) -> Result<(), PlotError> {
    let _ = p;
    let w_max = data.rpm.iter().copied().fold(0.0, f64::max).max(1.0);
    let (lo, hi) = bounds(data.thrust.iter());
    let reg = |w: f64| f.regression.value * w * w;
    let model = |w: f64| f.correction.value * f.pair_coefficient * w * w + f.linear_term.value * w;
    let curve = |g: &dyn Fn(f64) -> f64| {
        (0..=200)
            .map(|k| w_max * k as f64 / 200.0)
            .map(|w| (w, g(w)))
            .collect::<Vec<_>>()
    };
    render(path, (1400, 600), |root| {
        let root = root
            .titled("Thrust against rotor speed: the test stand, eq 3.22's regression and eq 3.25's model", ("sans-serif", 20))
            .map_err(|e| e.to_string())?;
        let (left, right) = root.split_horizontally(820);
        let (plot_area, legend_area) = left.split_horizontally(600);
        let mut chart = linear_chart(
            &plot_area,
            "Thrust, both rotors at the same speed",
            (0.0..w_max * 1.02, padded(lo.min(0.0), hi)),
            ("rotor speed (rpm)", "thrust (N)"),
            true,
        )?;
        dots(
            &mut chart,
            data.rpm
                .iter()
                .copied()
                .zip(data.thrust.iter().copied())
                .collect(),
            PALETTE[7],
        )?;
        line(&mut chart, curve(&reg), PALETTE[0], 2)?;
        line(&mut chart, curve(&model), PALETTE[3], 2)?;
        legend(
            &legend_area,
            [
                ("measured".to_string(), PALETTE[7], false),
                (
                    format!("eq 3.22: {:.4e}·ω²", f.regression.value),
                    PALETTE[0],
                    false,
                ),
                (
                    format!(
                        "eq 3.25: C = {:.4}, D = {:.3e}",
                        f.correction.value, f.linear_term.value
                    ),
                    PALETTE[3],
                    false,
                ),
            ]
            .into_iter(),
        )?;
        let r_reg: Vec<(f64, f64)> = data
            .rpm
            .iter()
            .zip(&data.thrust)
            .map(|(w, y)| (*w, y - reg(*w)))
            .collect();
        let r_mod: Vec<(f64, f64)> = data
            .rpm
            .iter()
            .zip(&data.thrust)
            .map(|(w, y)| (*w, y - model(*w)))
            .collect();
        let (a, b) = bounds(r_reg.iter().chain(&r_mod).map(|(_, r)| r));
        let m = a.abs().max(b.abs()).max(1e-6);
        let mut chart = linear_chart(
            &right,
            "Residuals (measured − model)",
            (0.0..w_max * 1.02, padded(-m, m)),
            ("rotor speed (rpm)", "residual (N)"),
            false,
        )?;
        line(
            &mut chart,
            vec![(0.0, 0.0), (w_max * 1.02, 0.0)],
            PALETTE[7],
            1,
        )?;
        dots(&mut chart, r_reg, PALETTE[0])?;
        dots(&mut chart, r_mod, PALETTE[3])?;
        Ok(())
    })
}

/// A named, coloured trace: (legend, colour, (t s, value) points).
type Curve = (String, RGBColor, Vec<(f64, f64)>);

/// One model's curves for [`draw_tf`].
pub struct TfCurves<'a> {
    /// Its order.
    pub order: Order,
    /// Its output on the estimation data.
    pub on_estimation: &'a [f64],
    /// Its output on the validation data.
    pub on_validation: Option<&'a [f64]>,
}

/// Samples to draw of `y` every `dt` s from sample `from`: at most about 1500 points.
fn trace(y: &[f64], dt: f64, from: usize) -> Vec<(f64, f64)> {
    let step = (y.len().saturating_sub(from) / 1500).max(1);
    (from..y.len())
        .step_by(step)
        .map(|k| (k as f64 * dt, y[k]))
        .filter(|(_, v)| v.is_finite())
        .collect()
}

/// Draws Figs 4.14–4.17: `estimation` = (output, dt), `validation` = (output, dt, first sample
/// of the validation part), the models' curves, and the chosen model.
pub fn draw_tf(
    path: &Path,
    estimation: (&[f64], f64),
    validation: Option<(&[f64], f64, usize)>,
    models: &[TfCurves],
    chosen: (usize, &TransferFunction),
) -> Result<(), PlotError> {
    render(path, (1500, 1000), |root| {
        let root = root
            .titled(
                "Transfer functions fitted to the recording (Figs 4.14–4.17 of the thesis)",
                ("sans-serif", 20),
            )
            .map_err(|e| e.to_string())?;
        let panels = root.split_evenly((2, 2));
        let data_panel = |area: &DrawingArea<BitMapBackend, plotters::coord::Shift>,
                          title: &str,
                          y: &[f64],
                          dt: f64,
                          from: usize,
                          curves: &[Curve]|
         -> Result<(), String> {
            let (area, legend_area) = area.split_horizontally(560);
            let data = trace(y, dt, from);
            let (lo, hi) = bounds(data.iter().map(|(_, v)| v));
            let t0 = from as f64 * dt;
            let t1 = (y.len().max(2) - 1) as f64 * dt;
            let mut chart = linear_chart(
                &area,
                title,
                (t0..t1.max(t0 + dt), padded(lo, hi)),
                ("t (s)", "output"),
                false,
            )?;
            line(&mut chart, data, BLACK, 2)?;
            let (clo, chi) = (lo - 0.5 * (hi - lo), hi + 0.5 * (hi - lo));
            for (_, colour, pts) in curves {
                line(
                    &mut chart,
                    pts.iter().map(|(t, v)| (*t, v.clamp(clo, chi))).collect(),
                    *colour,
                    1,
                )?;
            }
            legend(
                &legend_area,
                std::iter::once(("data".to_string(), RGBColor(0, 0, 0), false))
                    .chain(curves.iter().map(|(n, c, _)| (n.clone(), *c, false))),
            )
        };
        let colour = |i: usize| PALETTE[i % PALETTE.len()];
        let est_curves: Vec<_> = models
            .iter()
            .enumerate()
            .map(|(i, m)| {
                (
                    m.order.to_string(),
                    colour(i),
                    trace(m.on_estimation, estimation.1, 0),
                )
            })
            .collect();
        data_panel(
            &panels[0],
            "Estimation data and each model (Fig 4.14)",
            estimation.0,
            estimation.1,
            0,
            &est_curves,
        )?;
        let (vy, vdt, from) = validation.unwrap_or((estimation.0, estimation.1, 0));
        let val_curves: Vec<_> = models
            .iter()
            .enumerate()
            .map(|(i, m)| {
                (
                    m.order.to_string(),
                    colour(i),
                    trace(m.on_validation.unwrap_or(m.on_estimation), vdt, from),
                )
            })
            .collect();
        let title = if validation.is_some() {
            "Validation data and each model (Fig 4.15)"
        } else {
            "No validation data: estimation data again"
        };
        data_panel(&panels[1], title, vy, vdt, from, &val_curves)?;
        // Poles (x) and zeros (o) of the chosen model.
        let (poles, zeros) = (chosen.1.poles(), chosen.1.zeros());
        // Scaled to the poles; zeros far beyond them are drawn at the edge.
        let size = |z: &Complex<f64>| z.re.abs().max(z.im.abs());
        let m = poles.iter().map(size).fold(1e-12, f64::max) * 1.5;
        let zeros: Vec<Complex<f64>> = zeros
            .iter()
            .map(|z| Complex::new(z.re.clamp(-m, m), z.im.clamp(-m, m)))
            .collect();
        let mut chart = linear_chart(&panels[2], &format!("Poles (x) and zeros (o) of the chosen {} (Fig 4.16); zeros beyond the frame at its edge", models[chosen.0].order), (-m..m, -m..m), ("real (1/s)", "imaginary (1/s)"), false)?;
        line(&mut chart, vec![(0.0, -m), (0.0, m)], PALETTE[7], 1)?;
        chart
            .draw_series(
                poles
                    .iter()
                    .map(|z| Cross::new((z.re, z.im), 7, PALETTE[3].stroke_width(2))),
            )
            .map_err(|e| e.to_string())?;
        chart
            .draw_series(
                zeros
                    .iter()
                    .map(|z| Circle::new((z.re, z.im), 6, PALETTE[0].stroke_width(2))),
            )
            .map_err(|e| e.to_string())?;
        let best = &val_curves[chosen.0];
        data_panel(
            &panels[3],
            &format!(
                "The chosen {} on the validation data (Fig 4.17)",
                models[chosen.0].order
            ),
            vy,
            vdt,
            from,
            std::slice::from_ref(best),
        )?;
        Ok(())
    })
}
