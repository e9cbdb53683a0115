//! Sweep output: `envelope.csv` (`controller,kind,sign,duration_s,critical_magnitude,criterion,
//! upper_magnitude,runs,recovery_windows`), reading it back (for `sweep merge`), and `envelope.png` (log–log,
//! one curve per controller and sign, one panel per kind, the thesis's points marked).

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use super::classify::Kind;
use super::envelope::CellResult;
use crate::record::figure::{log_label, render, PALETTE};
use crate::record::plot::{legend, PlotError};

/// The CSV header.
pub const HEADER: &str =
    "controller,kind,sign,duration_s,critical_magnitude,criterion,upper_magnitude,runs,recovery_windows";

/// Recovery windows as one CSV field: `from-to` pairs joined by `;` (empty when none).
fn windows_field(w: &[(f64, f64)]) -> String {
    w.iter()
        .map(|(a, b)| format!("{a}-{b}"))
        .collect::<Vec<_>>()
        .join(";")
}

/// Parses [`windows_field`]'s text.
fn parse_windows(f: &str) -> Option<Vec<(f64, f64)>> {
    if f.trim().is_empty() {
        return Some(Vec::new());
    }
    f.split(';')
        .map(|w| {
            let (a, b) = w.split_once('-')?;
            Some((a.parse().ok()?, b.parse().ok()?))
        })
        .collect()
}

/// The CSV text of `rows`.
pub fn to_csv(rows: &[CellResult]) -> String {
    let mut s = String::from(HEADER);
    s.push('\n');
    for r in rows {
        s.push_str(&format!(
            "{},{},{},{},{},{},{},{},{}\n",
            r.controller.replace(',', ";"),
            r.kind.name(),
            r.sign,
            r.duration_s,
            r.critical_magnitude,
            r.criterion,
            r.upper_magnitude,
            r.runs,
            windows_field(&r.recovery_windows)
        ));
    }
    s
}

/// Parses CSV text written by [`to_csv`]; errors name the line.
pub fn from_csv(text: &str, file: &str) -> Result<Vec<CellResult>, String> {
    let mut lines = text.lines().enumerate();
    match lines.next() {
        Some((_, h)) if h.trim() == HEADER => {}
        _ => return Err(format!("{file}:1: expected the header `{HEADER}`")),
    }
    let mut out = Vec::new();
    for (i, line) in lines {
        if line.trim().is_empty() {
            continue;
        }
        let f: Vec<&str> = line.split(',').collect();
        let bad = |what: &str| format!("{file}:{}: {what}", i + 1);
        if f.len() != 9 {
            return Err(bad(&format!("expected 9 fields, found {}", f.len())));
        }
        let num = |k: usize| {
            f[k].parse::<f64>()
                .map_err(|_| bad(&format!("field {} `{}` is not a number", k + 1, f[k])))
        };
        out.push(CellResult {
            controller: f[0].to_string(),
            kind: Kind::parse(f[1]).ok_or_else(|| bad(&format!("unknown kind `{}`", f[1])))?,
            sign: if num(2)? > 0.0 { 1 } else { -1 },
            duration_s: num(3)?,
            critical_magnitude: num(4)?,
            criterion: f[5].to_string(),
            upper_magnitude: num(6)?,
            runs: num(7)? as u32,
            sim_steps: 0,
            recovery_windows: parse_windows(f[8])
                .ok_or_else(|| bad(&format!("recovery windows `{}` are not FROM-TO;…", f[8])))?,
        });
    }
    Ok(out)
}

/// The thesis's reported points: (kind, duration s, magnitude that recovers, magnitude that fails).
pub const THESIS_POINTS: &[(Kind, f64, f64, f64)] = &[
    (Kind::ForceX, 0.5, 74.0, 75.0),
    (Kind::Torque, 0.3, 0.015, 0.016),
];

/// How one curve of the envelope plot is drawn: one colour per controller, solid for the
/// positive sign and dashed for the negative.
#[derive(Debug, Clone, PartialEq)]
pub struct CurveStyle {
    /// Controller (series) label.
    pub controller: String,
    /// +1 or −1.
    pub sign: i8,
    /// Colour of the controller.
    pub colour: RGBColor,
    /// Dashed (the negative sign).
    pub dashed: bool,
}

/// The curves the envelope plot draws for `rows`, in order of first appearance.
pub fn curve_styles(rows: &[CellResult]) -> Vec<CurveStyle> {
    let mut controllers: Vec<&str> = Vec::new();
    let mut out: Vec<CurveStyle> = Vec::new();
    for r in rows {
        if !controllers.contains(&r.controller.as_str()) {
            controllers.push(&r.controller);
        }
        if out
            .iter()
            .any(|c| c.controller == r.controller && c.sign == r.sign)
        {
            continue;
        }
        let k = controllers
            .iter()
            .position(|c| *c == r.controller)
            .unwrap_or(0);
        out.push(CurveStyle {
            controller: r.controller.clone(),
            sign: r.sign,
            colour: PALETTE[k % PALETTE.len()],
            dashed: r.sign < 0,
        });
    }
    out
}

/// Draws the envelope plot: one panel per kind, log–log, legend to the right of the data,
/// the thesis's points as black crosses (recovers) and circles (fails), recovery windows above
/// the critical magnitude as vertical bars in the controller's colour.
pub fn plot(path: &Path, title: &str, rows: &[CellResult]) -> Result<(), PlotError> {
    let mut kinds: Vec<Kind> = rows.iter().map(|r| r.kind).collect();
    kinds.sort();
    kinds.dedup();
    let styles = curve_styles(rows);
    let width = 640 * kinds.len().max(1) as u32 + 280;
    render(path, (width, 600), |root| {
        let root = root
            .titled(title, ("sans-serif", 22))
            .map_err(|e| e.to_string())?;
        let (data, legend_area) = root.split_horizontally(width - 280);
        let panels = data.split_evenly((1, kinds.len().max(1)));
        for (area, kind) in panels.iter().zip(&kinds) {
            draw_kind(area, *kind, rows, &styles)?;
        }
        let mut entries: Vec<(String, RGBColor, bool)> = styles
            .iter()
            .map(|c| {
                let sign = if c.sign > 0 { "+" } else { "-" };
                (format!("{} ({sign})", c.controller), c.colour, c.dashed)
            })
            .collect();
        entries.push(("| recovers again".into(), BLACK, false));
        legend(&legend_area, entries.into_iter())?;
        let y = 40 + 22 * (styles.len() as i32 + 1);
        for (k, text) in ["x  thesis: recovers", "o  thesis: fails"]
            .iter()
            .enumerate()
        {
            legend_area
                .draw(&Text::new(
                    text.to_string(),
                    (8, y + 22 * k as i32),
                    ("sans-serif", 14).into_font(),
                ))
                .map_err(|e| e.to_string())?;
        }
        Ok(())
    })
}

/// One panel: the curves of one disturbance kind.
fn draw_kind(
    area: &DrawingArea<BitMapBackend, Shift>,
    kind: Kind,
    rows: &[CellResult],
    styles: &[CurveStyle],
) -> Result<(), String> {
    let mine: Vec<&CellResult> = rows
        .iter()
        .filter(|r| r.kind == kind && r.critical_magnitude > 0.0)
        .collect();
    let (mut lo, mut hi) = (f64::INFINITY, 0.0f64);
    for r in &mine {
        lo = lo.min(r.critical_magnitude);
        hi = hi.max(r.critical_magnitude);
        for w in &r.recovery_windows {
            if w.1.is_finite() {
                hi = hi.max(w.1);
            }
        }
    }
    for (k, _, a, b) in THESIS_POINTS {
        if *k == kind {
            lo = lo.min(*a);
            hi = hi.max(*b);
        }
    }
    if !lo.is_finite() || hi <= 0.0 {
        lo = 0.01;
        hi = 1.0;
    }
    let dmin = mine.iter().map(|r| r.duration_s).fold(0.05, f64::min) * 0.8;
    let dmax = mine.iter().map(|r| r.duration_s).fold(3.0, f64::max) * 1.25;
    let unit = kind.unit();
    let mut chart = ChartBuilder::on(area)
        .caption(format!("{} ({unit})", kind.name()), ("sans-serif", 18))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d(
            (dmin..dmax).log_scale(),
            ((lo * 0.7)..(hi * 1.4)).log_scale(),
        )
        .map_err(|e| e.to_string())?;
    chart
        .configure_mesh()
        .x_desc("disturbance duration (s)")
        .y_desc(format!("critical magnitude ({unit})"))
        .x_labels(8)
        .y_labels(10)
        .x_label_formatter(&log_label)
        .y_label_formatter(&log_label)
        .label_style(("sans-serif", 14))
        .draw()
        .map_err(|e| e.to_string())?;
    for st in styles {
        let cells: Vec<&&CellResult> = mine
            .iter()
            .filter(|r| r.controller == st.controller && r.sign == st.sign)
            .collect();
        let pts: Vec<(f64, f64)> = cells
            .iter()
            .map(|r| (r.duration_s, r.critical_magnitude))
            .collect();
        let line = st.colour.stroke_width(2);
        if st.dashed {
            chart
                .draw_series(DashedLineSeries::new(pts.clone(), 10, 6, line))
                .map_err(|e| e.to_string())?;
        } else {
            chart
                .draw_series(LineSeries::new(pts.clone(), line))
                .map_err(|e| e.to_string())?;
        }
        chart
            .draw_series(pts.iter().map(|p| Circle::new(*p, 3, st.colour.filled())))
            .map_err(|e| e.to_string())?;
        for r in &cells {
            for (a, b) in &r.recovery_windows {
                let top = if b.is_finite() { *b } else { hi * 1.3 };
                chart
                    .draw_series(std::iter::once(PathElement::new(
                        vec![(r.duration_s, *a), (r.duration_s, top)],
                        st.colour.stroke_width(4),
                    )))
                    .map_err(|e| e.to_string())?;
            }
        }
    }
    for (k, d, a, b) in THESIS_POINTS {
        if *k == kind {
            chart
                .draw_series([
                    Cross::new((*d, *a), 7, BLACK.stroke_width(2)).into_dyn(),
                    Circle::new((*d, *b), 6, BLACK.stroke_width(2)).into_dyn(),
                ])
                .map_err(|e| e.to_string())?;
        }
    }
    Ok(())
}
