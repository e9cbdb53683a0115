//! PNG figures like the thesis's Fig 4.1: positions, velocities, tilt angle, rate, thrust and
//! gimbal angle against time, drawn with `plotters` and an embedded DejaVu Sans font (so plots
//! work on machines without system fonts).

use std::path::Path;
use std::sync::Once;

use plotters::prelude::*;

use crate::sim::Snapshot;

static FONT: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");
static REGISTER: Once = Once::new();

/// Error while drawing.
#[derive(Debug, thiserror::Error)]
#[error("plot {path}: {msg}")]
pub struct PlotError {
    /// Output file.
    pub path: String,
    /// What went wrong.
    pub msg: String,
}

/// Registers the embedded font as `sans-serif` (once).
pub fn register_font() {
    REGISTER.call_once(|| {
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
    });
}

/// One panel: a title, a unit and named series.
struct Panel<'a> {
    title: &'a str,
    unit: &'a str,
    series: Vec<(&'a str, Vec<(f64, f64)>)>,
}

/// Draws the six-panel state-response figure of a run into `path` (PNG).
pub fn state_response(path: &Path, title: &str, rows: &[Snapshot]) -> Result<(), PlotError> {
    register_font();
    let err = |e: String| PlotError {
        path: path.display().to_string(),
        msg: e,
    };
    let col = |f: &dyn Fn(&Snapshot) -> f64| rows.iter().map(|s| (s.t, f(s))).collect::<Vec<_>>();
    let panels = [
        Panel {
            title: "Position",
            unit: "m",
            series: vec![
                ("north", col(&|s| s.pos_n[0])),
                ("up", col(&|s| -s.pos_n[2])),
                ("east", col(&|s| s.pos_n[1])),
            ],
        },
        Panel {
            title: "Velocity",
            unit: "m/s",
            series: vec![
                ("v north", col(&|s| s.vel_n[0])),
                ("v up", col(&|s| -s.vel_n[2])),
                ("v east", col(&|s| s.vel_n[1])),
            ],
        },
        Panel {
            title: "Tilt angle",
            unit: "deg",
            series: vec![
                ("theta = -pitch", col(&|s| -s.euler[1].to_degrees())),
                ("roll", col(&|s| s.euler[0].to_degrees())),
            ],
        },
        Panel {
            title: "Angular rate",
            unit: "deg/s",
            series: vec![
                ("-q", col(&|s| -s.rates_b[1].to_degrees())),
                ("p", col(&|s| s.rates_b[0].to_degrees())),
            ],
        },
        Panel {
            title: "Thrust",
            unit: "N",
            series: vec![("Ft", col(&|s| s.thrust))],
        },
        Panel {
            title: "Gimbal angle",
            unit: "deg",
            series: vec![
                ("psi = gimbal pitch", col(&|s| s.gimbal[1].to_degrees())),
                ("gimbal roll", col(&|s| s.gimbal[0].to_degrees())),
            ],
        },
    ];
    let root = BitMapBackend::new(path, (1400, 1000)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(e.to_string()))?;
    let root = root
        .titled(title, ("sans-serif", 28))
        .map_err(|e| err(e.to_string()))?;
    let areas = root.split_evenly((3, 2));
    let t_end = rows.last().map(|s| s.t).unwrap_or(1.0).max(1e-3);
    let colors = [BLUE, RED, GREEN];
    for (area, panel) in areas.iter().zip(panels.iter()) {
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for (_, s) in &panel.series {
            for (_, v) in s {
                lo = lo.min(*v);
                hi = hi.max(*v);
            }
        }
        if !lo.is_finite() || !hi.is_finite() {
            lo = -1.0;
            hi = 1.0;
        }
        let pad = ((hi - lo) * 0.08).max(1e-3);
        let mut chart = ChartBuilder::on(area)
            .caption(panel.title, ("sans-serif", 20))
            .margin(10)
            .x_label_area_size(35)
            .y_label_area_size(60)
            .build_cartesian_2d(0.0..t_end, (lo - pad)..(hi + pad))
            .map_err(|e| err(e.to_string()))?;
        chart
            .configure_mesh()
            .x_desc("t (s)")
            .y_desc(panel.unit)
            .label_style(("sans-serif", 14))
            .draw()
            .map_err(|e| err(e.to_string()))?;
        for (i, (name, s)) in panel.series.iter().enumerate() {
            let c = colors[i % colors.len()];
            chart
                .draw_series(LineSeries::new(s.iter().cloned(), c.stroke_width(2)))
                .map_err(|e| err(e.to_string()))?
                .label(*name)
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2))
                });
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .label_font(("sans-serif", 14))
            .draw()
            .map_err(|e| err(e.to_string()))?;
    }
    root.present().map_err(|e| err(e.to_string()))?;
    Ok(())
}
