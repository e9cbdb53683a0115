//! The parameters handler: the vehicle's own parameters (their MAVLink names) followed by
//! ArduPilot's names for the settings coaxsim shares with ArduCopter, as one indexed table.
//! It owns the values in force and returns what to send; the protocol forwards changes to the
//! physics.

use mavlink::dialects::ardupilotmega::*;

use super::ardupilot::{self, ApValues, AP_SPECS};
use crate::link::vehicle::outbox::{Say, To};
use crate::model::params::{find_spec, SPECS};
use crate::model::Params;
use crate::sim::port::Request;

/// Parameters that cannot change while the daemon runs.
const READ_ONLY: &[&str] = &["SIM_DT", "SIM_HOME_LAT", "SIM_HOME_LON", "SIM_HOME_ALT"];

/// Parameters listed: ours, then ArduPilot's names.
pub fn param_count() -> usize {
    SPECS.len() + AP_SPECS.len()
}

/// What changed with a PARAM_SET.
#[derive(Debug, PartialEq)]
pub enum Change {
    /// Nothing (unknown name, or refused).
    None,
    /// The vehicle's parameters (to hand to the physics).
    Vehicle(Box<Params>),
    /// The settings behind ArduPilot's names (failsafe, guidance, safety).
    ArduPilot,
}

/// What a PARAM_SET produced.
#[derive(Debug)]
pub struct SetOutcome {
    /// The PARAM_VALUE echo (what a parameter client waits for), if the name is known.
    pub echo: Option<MavMessage>,
    /// Why it was refused, for the requester.
    pub refused: Option<String>,
    /// A notice for everyone (a fault injected or cleared).
    pub announce: Option<String>,
    /// What changed.
    pub change: Change,
}

impl SetOutcome {
    /// What to say: the echo first (what a parameter client waits for), then the refusal, both
    /// to the requester; the notice to everyone (logged too).
    pub fn say(&mut self, sysid: u8) -> Vec<(To, Say)> {
        let warn = MavSeverity::MAV_SEVERITY_WARNING;
        let mut out: Vec<(To, Say)> = self
            .echo
            .take()
            .map(|m| (To::Requester, Say::Msg(m)))
            .into_iter()
            .collect();
        out.extend(
            self.refused
                .take()
                .map(|w| (To::Requester, Say::Text(warn, w))),
        );
        if let Some(text) = self.announce.take() {
            tracing::warn!("system {sysid}: {text}");
            out.push((To::All, Say::Text(warn, text)));
        }
        out
    }
}

impl ParamTable {
    /// What the physics must be told after `change` (`None`: nothing).
    pub fn request_for(&self, change: Change) -> Option<Request> {
        let ap = &self.ap;
        match change {
            Change::None => None,
            Change::Vehicle(next) => Some(Request::Params(next)),
            Change::ArduPilot => Some(Request::Guidance(
                ap.limits,
                ap.rtl_alt_m,
                ap.fence,
                ap.safety,
            )),
        }
    }
}

/// The values in force.
#[derive(Debug, Clone)]
pub struct ParamTable {
    /// The vehicle's parameters (as the physics has them).
    pub params: Params,
    /// The settings behind ArduPilot's names.
    pub ap: ApValues,
}

fn name_of(id: &mavlink::types::CharArray<16>) -> String {
    id.to_str().unwrap_or("").trim_end_matches('\0').to_string()
}

impl ParamTable {
    /// PARAM_VALUE for index `i` (None past the end).
    pub fn value(&self, i: usize) -> Option<MavMessage> {
        let (name, value) = match SPECS.get(i) {
            Some(spec) => (spec.mav, (spec.get)(&self.params)),
            None => {
                let a = AP_SPECS.get(i - SPECS.len())?;
                (a.name, (a.get)(&self.ap))
            }
        };
        Some(MavMessage::PARAM_VALUE(PARAM_VALUE_DATA {
            param_value: value as f32,
            param_count: param_count() as u16,
            param_index: i as u16,
            param_id: name.into(),
            param_type: MavParamType::MAV_PARAM_TYPE_REAL32,
        }))
    }

    /// Every PARAM_VALUE, in index order.
    pub fn list(&self) -> Vec<MavMessage> {
        (0..param_count()).filter_map(|i| self.value(i)).collect()
    }

    /// The answer to PARAM_REQUEST_READ (by index, or by name when the index is −1).
    pub fn read(&self, r: &PARAM_REQUEST_READ_DATA) -> Option<MavMessage> {
        let i = if r.param_index >= 0 {
            Some(r.param_index as usize).filter(|i| *i < param_count())
        } else {
            let name = name_of(&r.param_id);
            SPECS
                .iter()
                .position(|s| s.mav == name)
                .or_else(|| ardupilot::find(&name).map(|k| SPECS.len() + k))
        };
        self.value(i?)
    }

    /// PARAM_SET: applied if valid, refused with a reason otherwise; the value in force is
    /// echoed either way.
    pub fn set(&mut self, p: &PARAM_SET_DATA) -> SetOutcome {
        let name = name_of(&p.param_id);
        let x = p.param_value as f64;
        if let Some(k) = ardupilot::find(&name) {
            let spec = &AP_SPECS[k];
            let mut refused = ardupilot::check(spec, x).err();
            if refused.is_none() {
                let before = self.ap;
                (spec.set)(&mut self.ap, x);
                if let Err(why) = ardupilot::check_all(&self.ap) {
                    self.ap = before;
                    refused = Some(why);
                }
            }
            return SetOutcome {
                echo: self.value(SPECS.len() + k),
                change: if refused.is_none() {
                    Change::ArduPilot
                } else {
                    Change::None
                },
                refused: refused.map(|why| format!("{} refused: {why}", spec.name)),
                announce: None,
            };
        }
        let Some(spec) = find_spec(&name) else {
            return SetOutcome {
                echo: None,
                refused: None,
                announce: None,
                change: Change::None,
            };
        };
        let i = SPECS.iter().position(|s| s.mav == spec.mav).unwrap_or(0);
        let (mut refused, mut announce, mut change) = (None, None, Change::None);
        if READ_ONLY.contains(&spec.mav) {
            refused = Some("read-only while running".to_string());
        } else {
            let mut next = self.params.clone();
            match next.set(spec.mav, x) {
                Ok(()) => {
                    let (before, after) = (self.params.faults.describe(), next.faults.describe());
                    if before != after {
                        announce = Some(if after.is_empty() {
                            "Faults cleared".to_string()
                        } else {
                            format!("Fault injected: {}", after.join(", "))
                        });
                    }
                    self.params = next.clone();
                    change = Change::Vehicle(Box::new(next));
                }
                Err(e) => refused = Some(e.to_string()),
            }
        }
        SetOutcome {
            echo: self.value(i),
            refused: refused.map(|why| format!("{name} refused: {why}")),
            announce,
            change,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn set(name: &str, v: f32) -> PARAM_SET_DATA {
        PARAM_SET_DATA {
            param_value: v,
            target_system: 1,
            target_component: 1,
            param_id: name.into(),
            param_type: MavParamType::MAV_PARAM_TYPE_REAL32,
        }
    }

    fn echoed(o: &SetOutcome) -> f32 {
        match &o.echo {
            Some(MavMessage::PARAM_VALUE(v)) => v.param_value,
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn sets_are_applied_refused_or_announced() {
        let mut t = ParamTable {
            params: Params::default(),
            ap: ApValues::new(1, 5.0, 2200.0),
        };
        assert_eq!(t.list().len(), param_count());
        let o = t.set(&set("VEH_MASS", 1.2));
        assert_eq!(echoed(&o), 1.2);
        assert!(matches!(o.change, Change::Vehicle(ref p) if (p.vehicle.mass - 1.2).abs() < 1e-6));
        let o = t.set(&set("VEH_MASS", -1.0));
        assert_eq!(echoed(&o), 1.2, "the value in force");
        assert!(o.refused.unwrap().starts_with("VEH_MASS refused"));
        let o = t.set(&set("SIM_DT", 0.002));
        assert!(o.refused.unwrap().contains("read-only"));
        let o = t.set(&set("WPNAV_SPEED", 100.0));
        assert_eq!((echoed(&o), o.change), (100.0, Change::ArduPilot));
        assert_eq!(t.ap.limits.horizontal, 1.0);
        let o = t.set(&set("NO_SUCH", 1.0));
        assert!(o.echo.is_none() && o.change == Change::None);
    }
}
