//! Mission files users already have: QGroundControl `.plan` (JSON) and `QGC WPL 110` waypoint
//! files (as QGC and MAVProxy save them). A malformed file is refused with the line and reason.

use mavlink::dialects::ardupilotmega::*;
use num_traits::FromPrimitive;
use serde_json::Value;

use super::items::home_item;
use crate::link::vehicle::modes::AutopilotKind;
use crate::sim::geo::Home;

/// Why a mission file was refused.
#[derive(Debug, thiserror::Error)]
#[error("{file}:{line}: {reason}")]
pub struct MissionFileError {
    /// File name.
    pub file: String,
    /// 1-based line (0 when unknown).
    pub line: usize,
    /// Why.
    pub reason: String,
}

fn item(
    seq: u16,
    cmd: u32,
    frame: u32,
    p: [f64; 7],
    auto: bool,
) -> Result<MISSION_ITEM_INT_DATA, String> {
    let command = MavCmd::from_u32(cmd).ok_or_else(|| format!("unknown command {cmd}"))?;
    let frame = MavFrame::from_u32(frame).ok_or_else(|| format!("unknown frame {frame}"))?;
    let global = matches!(frame as u32, 0 | 3 | 5 | 6 | 10 | 11);
    let scale = if global { 1e7 } else { 1e4 };
    let xy = |v: f64, lim: f64| -> Result<i32, String> {
        if !v.is_finite() {
            return Ok(0);
        }
        if global && v.abs() > lim {
            return Err(format!("coordinate {v} out of range"));
        }
        let s = (v * scale).round();
        if s.abs() > i32::MAX as f64 {
            return Err(format!("coordinate {v} out of range"));
        }
        Ok(s as i32)
    };
    Ok(MISSION_ITEM_INT_DATA {
        param1: p[0] as f32,
        param2: p[1] as f32,
        param3: p[2] as f32,
        param4: p[3] as f32,
        x: xy(p[4], 90.0)?,
        y: xy(p[5], 180.0)?,
        z: p[6] as f32,
        seq,
        command,
        target_system: 0,
        target_component: 0,
        frame,
        current: 0,
        autocontinue: u8::from(auto),
        mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
    })
}

/// Parses a mission file (`.plan` JSON, or `QGC WPL 110` text) into items numbered as the
/// personality expects (with a home item at seq 0 for ArduPilot).
pub fn parse(
    text: &str,
    file: &str,
    home: &Home,
    kind: AutopilotKind,
) -> Result<Vec<MISSION_ITEM_INT_DATA>, MissionFileError> {
    let err = |line: usize, reason: String| MissionFileError {
        file: file.into(),
        line,
        reason,
    };
    let trimmed = text.trim_start();
    if trimmed.starts_with('{') {
        parse_plan(text, home, kind).map_err(|(line, r)| err(line, r))
    } else if trimmed.starts_with("QGC WPL") {
        parse_wpl(text, kind).map_err(|(line, r)| err(line, r))
    } else {
        Err(err(
            1,
            "not a QGroundControl .plan (JSON) or `QGC WPL 110` file".into(),
        ))
    }
}

fn parse_wpl(
    text: &str,
    kind: AutopilotKind,
) -> Result<Vec<MISSION_ITEM_INT_DATA>, (usize, String)> {
    let mut lines = text.lines().enumerate();
    let (_, head) = lines.next().ok_or((1, "empty file".to_string()))?;
    if head.split_whitespace().nth(2) != Some("110") {
        return Err((
            1,
            format!(
                "unsupported header `{}` (expected `QGC WPL 110`)",
                head.trim()
            ),
        ));
    }
    let mut out = Vec::new();
    for (i, line) in lines {
        let n = i + 1;
        if line.trim().is_empty() {
            continue;
        }
        let f: Vec<&str> = line.split_whitespace().collect();
        if f.len() != 12 {
            return Err((n, format!("expected 12 fields, found {}", f.len())));
        }
        let num = |k: usize| -> Result<f64, (usize, String)> {
            f[k].parse::<f64>()
                .map_err(|_| (n, format!("field {} `{}` is not a number", k + 1, f[k])))
        };
        let int = |k: usize| -> Result<u32, (usize, String)> {
            f[k].parse::<u32>()
                .map_err(|_| (n, format!("field {} `{}` is not an integer", k + 1, f[k])))
        };
        let seq = int(0)?;
        if seq as usize != out.len() {
            return Err((n, format!("sequence {seq}, expected {}", out.len())));
        }
        let p = [
            num(4)?,
            num(5)?,
            num(6)?,
            num(7)?,
            num(8)?,
            num(9)?,
            num(10)?,
        ];
        out.push(item(seq as u16, int(3)?, int(2)?, p, int(11)? != 0).map_err(|r| (n, r))?);
    }
    if kind == AutopilotKind::Generic && !out.is_empty() {
        out.remove(0);
        for (i, it) in out.iter_mut().enumerate() {
            it.seq = i as u16;
        }
    }
    Ok(out)
}

fn parse_plan(
    text: &str,
    home: &Home,
    kind: AutopilotKind,
) -> Result<Vec<MISSION_ITEM_INT_DATA>, (usize, String)> {
    let v: Value = serde_json::from_str(text).map_err(|e| (e.line(), e.to_string()))?;
    if v.get("fileType").and_then(Value::as_str) != Some("Plan") {
        return Err((1, "`fileType` must be \"Plan\"".into()));
    }
    let items = v
        .pointer("/mission/items")
        .and_then(Value::as_array)
        .ok_or((1, "missing `mission.items` array".to_string()))?;
    let mut out = Vec::new();
    if kind == AutopilotKind::ArduPilot {
        out.push(home_item(home, (0, 0)));
    }
    for (i, it) in items.iter().enumerate() {
        let line = super::plan_lines::line_of_item(text, i);
        let bad = |r: &str| (line, format!("item {}: {r}", i + 1));
        if it.get("type").and_then(Value::as_str) != Some("SimpleItem") {
            return Err(bad("only SimpleItem is supported (survey/complex items: export them as waypoints in QGC)"));
        }
        let cmd = it
            .get("command")
            .and_then(Value::as_u64)
            .ok_or_else(|| bad("missing integer `command`"))?;
        let frame = it
            .get("frame")
            .and_then(Value::as_u64)
            .ok_or_else(|| bad("missing integer `frame`"))?;
        let params = it
            .get("params")
            .and_then(Value::as_array)
            .ok_or_else(|| bad("missing `params` array"))?;
        if params.len() != 7 {
            return Err(bad(&format!(
                "`params` has {} values, expected 7",
                params.len()
            )));
        }
        let mut p = [f64::NAN; 7];
        for (k, x) in params.iter().enumerate() {
            p[k] = match x {
                Value::Null => f64::NAN,
                Value::Number(n) => n.as_f64().unwrap_or(f64::NAN),
                _ => return Err(bad(&format!("params[{k}] is not a number or null"))),
            };
        }
        let auto = it
            .get("autoContinue")
            .and_then(Value::as_bool)
            .unwrap_or(true);
        let seq = out.len() as u16;
        out.push(item(seq, cmd as u32, frame as u32, p, auto).map_err(|r| bad(&r))?);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    const HOME: Home = Home {
        lat_deg: -35.363262,
        lon_deg: 149.165237,
        alt_m: 584.0,
    };

    #[test]
    fn wpl_round_numbers_and_errors() {
        let text = "QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t-35.363262\t149.165237\t584\t1\n\
                    1\t0\t3\t22\t0\t0\t0\t0\t0\t0\t5\t1\n2\t0\t3\t16\t0\t0\t0\t0\t-35.3632\t149.1652\t5\t1\n";
        let items = parse(text, "m.txt", &HOME, AutopilotKind::ArduPilot).unwrap();
        assert_eq!(items.len(), 3);
        assert_eq!(items[1].command, MavCmd::MAV_CMD_NAV_TAKEOFF);
        assert_eq!(items[2].x, -353632000);
        let generic = parse(text, "m.txt", &HOME, AutopilotKind::Generic).unwrap();
        assert_eq!((generic.len(), generic[0].seq), (2, 0));
        let bad = text.replace("\t22\t", "\tx\t");
        let e = parse(&bad, "m.txt", &HOME, AutopilotKind::ArduPilot).unwrap_err();
        assert_eq!(e.line, 3, "{e}");
        assert!(e.to_string().contains("m.txt:3") && e.to_string().contains("integer"));
    }

    #[test]
    fn plan_items_and_errors() {
        let text = r#"{"fileType": "Plan", "version": 1, "mission": {"items": [
  {"type": "SimpleItem", "command": 22, "frame": 3, "params": [0, 0, 0, null, 0, 0, 5], "autoContinue": true},
  {"type": "SimpleItem", "command": 16, "frame": 3, "params": [0, 0, 0, null, -35.3632, 149.1652, 5], "autoContinue": true}
], "plannedHomePosition": [-35.363262, 149.165237, 584]}}"#;
        let items = parse(text, "m.plan", &HOME, AutopilotKind::ArduPilot).unwrap();
        assert_eq!(items.len(), 3);
        assert!(items[2].param4.is_nan());
        let bad = text.replace("\"command\": 16", "\"command\": \"x\"");
        let e = parse(&bad, "m.plan", &HOME, AutopilotKind::ArduPilot).unwrap_err();
        assert_eq!(e.line, 3, "{e}");
        // An item without its `command` key (found by the fuzzer: it was named at line 0).
        let bad = text.replace("\"command\": 16", "\"comand\": 16");
        let e = parse(&bad, "m.plan", &HOME, AutopilotKind::ArduPilot).unwrap_err();
        assert_eq!(e.line, 3, "{e}");
        assert!(
            e.to_string()
                .starts_with("m.plan:3: item 2: missing integer `command`"),
            "{e}"
        );
        let e = parse(
            "{\"fileType\": \"Plan\",",
            "m.plan",
            &HOME,
            AutopilotKind::ArduPilot,
        )
        .unwrap_err();
        assert!(e.line >= 1 && !e.reason.is_empty());
    }
}
