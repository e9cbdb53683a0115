//! The comparison figure of two flights flown on the same inputs (a recorded flight replayed,
//! and replayed again on a changed vehicle or controller): altitude, north, east, tilt, thrust
//! and gimbal pitch of both against time.

use std::path::Path;

use super::figure::{PlotError, PALETTE};
use super::plot::{six_panels, Panel, Series};
use crate::sim::Snapshot;

/// The six panels of two runs, `a` and `b`, named `names`.
pub fn comparison_panels(a: &[Snapshot], b: &[Snapshot], names: [&'static str; 2]) -> Vec<Panel> {
    type Get = fn(&Snapshot) -> f64;
    let quantities: [(&'static str, &'static str, Get); 6] = [
        ("Altitude", "m", |s| -s.pos_n[2]),
        ("North", "m", |s| s.pos_n[0]),
        ("East", "m", |s| s.pos_n[1]),
        ("Tilt", "deg", |s| {
            (s.euler[0].cos() * s.euler[1].cos())
                .clamp(-1.0, 1.0)
                .acos()
                .to_degrees()
        }),
        ("Thrust", "N", |s| s.thrust),
        ("Gimbal pitch", "deg", |s| s.gimbal[1].to_degrees()),
    ];
    quantities
        .iter()
        .map(|(title, unit, get)| Panel {
            title,
            unit,
            series: [a, b]
                .iter()
                .zip(names)
                .zip([0, 3])
                .map(|((rows, name), c)| Series {
                    name,
                    colour: PALETTE[c],
                    points: rows.iter().map(|s| (s.t, get(s))).collect(),
                })
                .collect(),
        })
        .collect()
}

/// Draws the comparison of runs `a` and `b` (named `names`) into `path` (PNG, 1400 × 1000 px).
pub fn comparison(
    path: &Path,
    title: &str,
    a: &[Snapshot],
    b: &[Snapshot],
    names: [&'static str; 2],
) -> Result<(), PlotError> {
    let panels = comparison_panels(a, b, names);
    let end = |r: &[Snapshot]| r.last().map_or(0.0, |s| s.t);
    let t_end = end(a).max(end(b)).max(1e-3);
    six_panels(path, title, &panels, t_end)
}
