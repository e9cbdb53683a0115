//! Sweep output: `envelope.csv` (`controller,kind,sign,duration_s,critical_magnitude,criterion,
//! upper_magnitude,runs`), reading it back (for `sweep merge`), and `envelope.png` (log–log,
//! one curve per controller and sign, one panel per kind, the thesis's points marked).

use std::path::Path;

use plotters::prelude::*;

use super::classify::Kind;
use super::envelope::CellResult;
use crate::record::plot::PlotError;

/// The CSV header.
pub const HEADER: &str =
    "controller,kind,sign,duration_s,critical_magnitude,criterion,upper_magnitude,runs";

/// The CSV text of `rows`.
pub fn to_csv(rows: &[CellResult]) -> String {
    let mut s = String::from(HEADER);
    s.push('\n');
    for r in rows {
        s.push_str(&format!(
            "{},{},{},{},{},{},{},{}\n",
            r.controller.replace(',', ";"),
            r.kind.name(),
            r.sign,
            r.duration_s,
            r.critical_magnitude,
            r.criterion,
            r.upper_magnitude,
            r.runs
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
        if f.len() != 8 {
            return Err(bad(&format!("expected 8 fields, found {}", f.len())));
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
        });
    }
    Ok(out)
}

/// The thesis's reported points: (kind, duration s, magnitude that recovers, magnitude that fails).
pub const THESIS_POINTS: &[(Kind, f64, f64, f64)] = &[
    (Kind::ForceX, 0.5, 74.0, 75.0),
    (Kind::Torque, 0.3, 0.015, 0.016),
];

/// Draws the envelope plot.
pub fn plot(path: &Path, title: &str, rows: &[CellResult]) -> Result<(), PlotError> {
    crate::record::plot::register_font();
    let err = |e: String| PlotError {
        path: path.display().to_string(),
        msg: e,
    };
    let mut kinds: Vec<Kind> = rows.iter().map(|r| r.kind).collect();
    kinds.sort();
    kinds.dedup();
    let root = BitMapBackend::new(path, (700 * kinds.len().max(1) as u32, 600)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(e.to_string()))?;
    let root = root
        .titled(title, ("sans-serif", 24))
        .map_err(|e| err(e.to_string()))?;
    let panels = root.split_evenly((1, kinds.len().max(1)));
    let palette = [BLUE, RED, GREEN, MAGENTA, CYAN, BLACK];
    for (area, kind) in panels.iter().zip(&kinds) {
        let mine: Vec<&CellResult> = rows
            .iter()
            .filter(|r| r.kind == *kind && r.critical_magnitude > 0.0)
            .collect();
        let (mut lo, mut hi) = (f64::INFINITY, 0.0f64);
        for r in &mine {
            lo = lo.min(r.critical_magnitude);
            hi = hi.max(r.critical_magnitude);
        }
        for (k, _, a, b) in THESIS_POINTS {
            if k == kind {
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
        let mut chart = ChartBuilder::on(area)
            .caption(
                format!("{} ({})", kind.name(), kind.unit()),
                ("sans-serif", 20),
            )
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(70)
            .build_cartesian_2d(
                (dmin..dmax).log_scale(),
                ((lo * 0.7)..(hi * 1.4)).log_scale(),
            )
            .map_err(|e| err(e.to_string()))?;
        chart
            .configure_mesh()
            .x_desc("duration (s)")
            .y_desc(format!("critical magnitude ({})", kind.unit()))
            .x_labels(6)
            .y_labels(8)
            .x_label_formatter(&|x| format!("{x:.2}"))
            .y_label_formatter(&|y| format!("{y:.3}"))
            .label_style(("sans-serif", 14))
            .draw()
            .map_err(|e| err(e.to_string()))?;
        let mut labels: Vec<(String, i8)> = mine
            .iter()
            .map(|r| (r.controller.clone(), r.sign))
            .collect();
        labels.dedup();
        let mut seen = Vec::new();
        for l in labels {
            if !seen.contains(&l) {
                seen.push(l);
            }
        }
        for (i, (label, sign)) in seen.iter().enumerate() {
            let c = palette[i % palette.len()];
            let pts: Vec<(f64, f64)> = mine
                .iter()
                .filter(|r| &r.controller == label && r.sign == *sign)
                .map(|r| (r.duration_s, r.critical_magnitude))
                .collect();
            let style = if *sign > 0 {
                c.stroke_width(2)
            } else {
                c.mix(0.6).stroke_width(1)
            };
            chart
                .draw_series(LineSeries::new(pts.clone(), style))
                .map_err(|e| err(e.to_string()))?
                .label(format!("{label} ({})", if *sign > 0 { "+" } else { "-" }))
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], style));
            chart
                .draw_series(pts.iter().map(|p| Circle::new(*p, 3, c.filled())))
                .map_err(|e| err(e.to_string()))?;
        }
        for (k, d, a, _) in THESIS_POINTS {
            if k == kind {
                chart
                    .draw_series(std::iter::once(Cross::new(
                        (*d, *a),
                        8,
                        BLACK.stroke_width(3),
                    )))
                    .map_err(|e| err(e.to_string()))?
                    .label("thesis (recovers)")
                    .legend(|(x, y)| Cross::new((x + 10, y), 5, BLACK.stroke_width(2)));
            }
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font(("sans-serif", 13))
            .draw()
            .map_err(|e| err(e.to_string()))?;
    }
    root.present().map_err(|e| err(e.to_string()))?;
    Ok(())
}
