//! `thrust.png`: the thesis's thrust figures redrawn from the parameters (left: thrust against
//! rotor speed, Figs 4.12/4.13; right: the step response of the printed transfer function of
//! eq 4.4, Figs 4.14/4.15's model, against the steady value a stable model would reach).

use std::path::Path;

use plotters::prelude::*;

use super::figure::{linear_chart, render, PALETTE};
use super::plot::{legend, PlotError};
use crate::model::sysid;
use crate::model::thrust::ThrustCurves;
use crate::model::Params;

/// Draws the figure: curves up to `max_rpm`, `step` = eq 4.4's response to a step of
/// `step_rpm` rpm as (t s, N).
pub fn draw(
    path: &Path,
    p: &Params,
    max_rpm: f64,
    step: &[(f64, f64)],
    step_rpm: f64,
) -> Result<(), PlotError> {
    let c = ThrustCurves::new(p);
    type Curve = (&'static str, fn(&ThrustCurves, f64) -> f64, bool);
    let curves: [Curve; 5] = [
        ("eq 3.19 ideal, one disc", ThrustCurves::ideal_single, true),
        (
            "eq 3.21 ideal, coaxial pair",
            ThrustCurves::ideal_coax,
            true,
        ),
        (
            "eq 3.22 test-stand regression",
            ThrustCurves::regression,
            true,
        ),
        (
            "eq 3.25, C on the pair (ours)",
            ThrustCurves::corrected_pair,
            false,
        ),
        (
            "eq 3.25, F1 as the total",
            ThrustCurves::corrected_single,
            false,
        ),
    ];
    let marks = [("hover", p.hover_thrust()), ("18 N", 18.0)];
    render(path, (1500, 650), |root| {
        let root = root
            .titled(
                "Thrust against rotor speed, and the system-identification transfer function (eq 4.4)",
                ("sans-serif", 22),
            )
            .map_err(|e| e.to_string())?;
        let (left, right) = root.split_horizontally(900);
        let (plot_area, legend_area) = left.split_horizontally(640);
        let f_max = curves
            .iter()
            .map(|(_, f, _)| f(&c, max_rpm))
            .fold(20.0, f64::max);
        let mut chart = linear_chart(
            &plot_area,
            "Thrust, both rotors at the same speed",
            (0.0..max_rpm, 0.0..f_max.min(40.0)),
            ("rotor speed (rpm)", "thrust (N)"),
            true,
        )?;
        let mut entries = Vec::new();
        for (i, (name, f, dashed)) in curves.iter().enumerate() {
            let colour = PALETTE[i];
            let pts: Vec<(f64, f64)> = (0..=400)
                .map(|k| max_rpm * k as f64 / 400.0)
                .map(|w| (w, f(&c, w)))
                .filter(|(_, y)| *y <= 40.0)
                .collect();
            if *dashed {
                chart
                    .draw_series(DashedLineSeries::new(pts, 8, 5, colour.stroke_width(2)))
                    .map_err(|e| e.to_string())?;
            } else {
                chart
                    .draw_series(LineSeries::new(pts, colour.stroke_width(2)))
                    .map_err(|e| e.to_string())?;
            }
            entries.push((name.to_string(), colour, *dashed));
        }
        for (name, f) in marks {
            for (pair, colour) in [(true, PALETTE[3]), (false, PALETTE[4])] {
                let w = c.rpm_for(f, pair);
                chart
                    .draw_series(std::iter::once(Circle::new((w, f), 5, colour.filled())))
                    .map_err(|e| e.to_string())?;
                let label = format!("{name}: {w:.0} rpm");
                let dy = if pair { -22 } else { 6 };
                chart
                    .draw_series(std::iter::once(
                        EmptyElement::at((w, f))
                            + Text::new(label, (8, dy), ("sans-serif", 13).into_font()),
                    ))
                    .map_err(|e| e.to_string())?;
            }
        }
        legend(&legend_area, entries.into_iter())?;
        // Time in hours: the printed model's slow poles have periods of about 18 minutes.
        let step: Vec<(f64, f64)> = step.iter().map(|(t, y)| (t / 3600.0, *y)).collect();
        let t_end = step.last().map_or(1.0, |s| s.0).max(1e-3);
        let steady = sysid::dc_gain() * step_rpm;
        let (lo, hi) = step
            .iter()
            .fold((0.0f64, steady), |(a, b), s| (a.min(s.1), b.max(s.1)));
        let pad = (hi - lo) * 0.05 + 1e-9;
        let mut chart = linear_chart(
            &right,
            &format!("eq 4.4 as printed: step of {step_rpm:.0} rpm"),
            (0.0..t_end, (lo - pad)..(hi + pad)),
            ("t (hours)", "thrust (N)"),
            true,
        )?;
        chart
            .draw_series(LineSeries::new(
                step.iter().copied(),
                PALETTE[3].stroke_width(1),
            ))
            .map_err(|e| e.to_string())?;
        chart
            .draw_series(DashedLineSeries::new(
                [(0.0, steady), (t_end, steady)],
                8,
                5,
                PALETTE[7].stroke_width(2),
            ))
            .map_err(|e| e.to_string())?;
        let unstable = sysid::poles().iter().filter(|z| z.re > 0.0).count();
        let note = format!(
            "dashed: DC gain x step = {steady:.2} N; {unstable} pole(s) in the right half plane"
        );
        right
            .draw(&Text::new(note, (95, 60), ("sans-serif", 14).into_font()))
            .map_err(|e| e.to_string())?;
        Ok(())
    })
}
