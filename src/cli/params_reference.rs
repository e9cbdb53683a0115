//! The parameter reference (`coaxsim params --reference`, checked into `docs/parameters.md`):
//! every key of the embedded parameter file with its unit, range, default and what it does
//! (the file's own comment above the key), its MAVLink name, and ArduPilot's name where
//! ArduCopter has the same setting. Generated, so it cannot drift from the schema.

use std::fmt::Write;

use coaxsim::model::params::{find_spec, DEFAULT_TOML};

/// Our keys that ArduCopter has under the same name.
const SAME_IN_ARDUPILOT: &[&str] = &["BATT_CAPACITY"];

/// One key of the file: its section, name, value text and comment.
struct Entry {
    key: String,
    value: String,
    comment: String,
}

fn entries(toml: &str) -> Vec<Entry> {
    let mut out = Vec::new();
    let (mut section, mut comment) = (String::new(), Vec::<String>::new());
    for line in toml.lines() {
        let t = line.trim();
        if let Some(s) = t.strip_prefix('[').and_then(|s| s.strip_suffix(']')) {
            section = s.to_string();
            comment.clear();
        } else if let Some(c) = t.strip_prefix('#') {
            comment.push(c.trim().to_string());
        } else if let Some((k, v)) = t.split_once('=') {
            if !section.is_empty() {
                out.push(Entry {
                    key: format!("{section}.{}", k.trim()),
                    value: v.trim().to_string(),
                    comment: comment.join(" "),
                });
            }
            comment.clear();
        } else {
            comment.clear();
        }
    }
    out
}

/// Markdown-safe cell text.
fn cell(s: &str) -> String {
    s.replace('|', "\\|")
}

/// The reference as Markdown: one table of the vehicle's keys, then ArduPilot's names.
pub fn reference() -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "| key | MAVLink | ArduPilot | type | unit | range | default | what it does |\n|---|---|---|---|---|---|---|---|"
    );
    for e in entries(DEFAULT_TOML) {
        let (mav, ty, unit, range) = match find_spec(&e.key) {
            Some(p) => (
                format!("`{}`", p.mav),
                p.ty.mavlink_name(),
                p.unit.to_string(),
                format!("{} – {}", p.min, p.max),
            ),
            None => ("—".into(), "", "".into(), "—".into()),
        };
        let ap = find_spec(&e.key)
            .filter(|p| SAME_IN_ARDUPILOT.contains(&p.mav))
            .map_or("—".to_string(), |p| format!("`{}`", p.mav));
        let _ = writeln!(
            s,
            "| `{}` | {mav} | {ap} | {ty} | {} | {range} | `{}` | {} |",
            e.key,
            cell(&unit),
            cell(&e.value),
            cell(&e.comment)
        );
    }
    let _ = writeln!(
        s,
        "\nArduPilot's names coaxsim answers to (after the vehicle's own in PARAM_VALUE order):\n\n\
         | ArduPilot | type | range | read-only | default |\n|---|---|---|---|---|"
    );
    let ap = coaxsim::link::params::ardupilot::ApValues::new(
        1,
        0.0,
        coaxsim::model::Params::default().battery.capacity_mah,
    );
    for a in coaxsim::link::params::ardupilot::AP_SPECS {
        let ro = if a.read_only { "yes" } else { "" };
        let _ = writeln!(
            s,
            "| `{}` | {} | {} – {} | {ro} | {} |",
            a.name,
            a.ty.mavlink_name(),
            a.min,
            a.max,
            (a.get)(&ap)
        );
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_key_of_the_file_has_a_row_with_its_comment() {
        let r = reference();
        let rows = entries(DEFAULT_TOML);
        assert!(rows.len() > 40);
        assert!(
            rows.iter().all(|e| !e.comment.is_empty()),
            "every key is documented in the file"
        );
        assert!(r.contains(
            "| `vehicle.mass` | `VEH_MASS` | — | REAL32 | kg | 0.1 – 20 | `0.9` | Total mass"
        ));
        assert!(r.contains("| `FRAME_TYPE` | INT8 | 1 – 1 | yes | 1 |"));
        assert!(
            r.contains("| `battery.capacity_mah` | `BATT_CAPACITY` | `BATT_CAPACITY` | INT32 |")
        );
    }
}
