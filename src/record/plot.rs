//! PNG figures like the thesis's Fig 4.1: position, velocity, tilt angle, rate, thrust and
//! gimbal angle against time, drawn with `plotters` and an embedded DejaVu Sans font (so plots
//! work on machines without system fonts). A planar run shows only its plane's series.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use super::figure::{linear_chart, render, PALETTE};
pub use super::figure::{register_font, PlotError};
use crate::sim::Snapshot;

/// One curve of a panel.
#[derive(Debug, Clone)]
pub struct Series {
    /// Legend text.
    pub name: &'static str,
    /// Colour.
    pub colour: RGBColor,
    /// (t s, value) points.
    pub points: Vec<(f64, f64)>,
}

/// One panel: a title, the unit of its values and its curves.
#[derive(Debug, Clone)]
pub struct Panel {
    /// Title.
    pub title: &'static str,
    /// Unit of the y axis.
    pub unit: &'static str,
    /// Curves, drawn in order.
    pub series: Vec<Series>,
}

/// The six panels of a run's state response; `planar` leaves out the out-of-plane series
/// (east, roll, roll rate, gimbal roll), which are zero for the planar model.
pub fn state_panels(rows: &[Snapshot], planar: bool) -> Vec<Panel> {
    let col = |f: &dyn Fn(&Snapshot) -> f64| rows.iter().map(|s| (s.t, f(s))).collect::<Vec<_>>();
    let s = |name, colour: usize, points| Series {
        name,
        colour: PALETTE[colour],
        points,
    };
    let mut panels = vec![
        Panel {
            title: "Position",
            unit: "m",
            series: vec![
                s("north (x)", 0, col(&|s| s.pos_n[0])),
                s("up (y)", 1, col(&|s| -s.pos_n[2])),
                s("east", 2, col(&|s| s.pos_n[1])),
            ],
        },
        Panel {
            title: "Velocity",
            unit: "m/s",
            series: vec![
                s("v north", 0, col(&|s| s.vel_n[0])),
                s("v up", 1, col(&|s| -s.vel_n[2])),
                s("v east", 2, col(&|s| s.vel_n[1])),
            ],
        },
        Panel {
            title: "Tilt angle",
            unit: "deg",
            series: vec![
                s("theta = -pitch", 0, col(&|s| -s.euler[1].to_degrees())),
                s("roll", 2, col(&|s| s.euler[0].to_degrees())),
            ],
        },
        Panel {
            title: "Angular rate",
            unit: "deg/s",
            series: vec![
                s("theta rate = -q", 0, col(&|s| -s.rates_b[1].to_degrees())),
                s("p", 2, col(&|s| s.rates_b[0].to_degrees())),
            ],
        },
        Panel {
            title: "Thrust",
            unit: "N",
            series: vec![s("Ft", 3, col(&|s| s.thrust))],
        },
        Panel {
            title: "Gimbal angle",
            unit: "deg",
            series: vec![
                s("psi = gimbal pitch", 4, col(&|s| s.gimbal[1].to_degrees())),
                s("gimbal roll", 2, col(&|s| s.gimbal[0].to_degrees())),
            ],
        },
    ];
    if planar {
        const OUT_OF_PLANE: [&str; 5] = ["east", "v east", "roll", "p", "gimbal roll"];
        for p in &mut panels {
            p.series.retain(|s| !OUT_OF_PLANE.contains(&s.name));
        }
    }
    panels
}

/// Draws the six-panel state-response figure of a run into `path` (PNG, 1400 × 1000 px).
pub fn state_response(
    path: &Path,
    title: &str,
    rows: &[Snapshot],
    planar: bool,
) -> Result<(), PlotError> {
    let t_end = rows.last().map(|s| s.t).unwrap_or(1.0).max(1e-3);
    six_panels(path, title, &state_panels(rows, planar), t_end)
}

/// Draws `panels` (up to six, three rows of two) under `title` over 0..`t_end` s into `path`
/// (PNG, 1400 × 1000 px).
pub fn six_panels(path: &Path, title: &str, panels: &[Panel], t_end: f64) -> Result<(), PlotError> {
    render(path, (1400, 1000), |root| {
        let root = root
            .titled(title, ("sans-serif", 26))
            .map_err(|e| e.to_string())?;
        for (area, panel) in root.split_evenly((3, 2)).iter().zip(panels) {
            draw_panel(area, panel, t_end)?;
        }
        Ok(())
    })
}

/// Draws one panel with its legend to the right of the data.
fn draw_panel(
    area: &DrawingArea<BitMapBackend, Shift>,
    panel: &Panel,
    t_end: f64,
) -> Result<(), String> {
    let (lo, hi) = panel
        .series
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p.1))
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    let (lo, hi) = if lo.is_finite() {
        (lo, hi)
    } else {
        (-1.0, 1.0)
    };
    let pad = ((hi - lo) * 0.08).max(1e-3);
    let (plot_area, legend_area) = area.split_horizontally(area.dim_in_pixel().0 - 150);
    let mut chart = linear_chart(
        &plot_area,
        &format!("{} ({})", panel.title, panel.unit),
        (0.0..t_end, (lo - pad)..(hi + pad)),
        ("t (s)", panel.unit),
        false,
    )?;
    for s in &panel.series {
        chart
            .draw_series(LineSeries::new(
                s.points.iter().copied(),
                s.colour.stroke_width(2),
            ))
            .map_err(|e| e.to_string())?;
    }
    legend(
        &legend_area,
        panel
            .series
            .iter()
            .map(|s| (s.name.to_string(), s.colour, false)),
    )
}

/// A legend drawn in its own area (outside the data): one line sample and name per entry;
/// `dashed` entries get a dashed sample.
pub fn legend(
    area: &DrawingArea<BitMapBackend, Shift>,
    entries: impl Iterator<Item = (String, RGBColor, bool)>,
) -> Result<(), String> {
    let style = ("sans-serif", 14).into_font().color(&BLACK);
    for (i, (name, colour, dashed)) in entries.enumerate() {
        let y = 40 + 22 * i as i32;
        if dashed {
            for k in 0..3 {
                area.draw(&PathElement::new(
                    vec![(4 + 8 * k, y), (9 + 8 * k, y)],
                    colour.stroke_width(2),
                ))
                .map_err(|e| e.to_string())?;
            }
        } else {
            area.draw(&PathElement::new(
                vec![(4, y), (26, y)],
                colour.stroke_width(2),
            ))
            .map_err(|e| e.to_string())?;
        }
        area.draw(&Text::new(name, (32, y - 8), style.clone()))
            .map_err(|e| e.to_string())?;
    }
    Ok(())
}
