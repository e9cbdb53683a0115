//! The parameters handler: the vehicle's own parameters (their MAVLink names) followed by
//! ArduPilot's names for the settings coaxsim shares with ArduCopter, as one indexed table.
//! It owns the values in force and returns what to send; the protocol forwards changes to the
//! physics.

use mavlink::dialects::ardupilotmega::*;

use super::ardupilot::{self, ApValues, AP_SPECS};
use crate::link::vehicle::outbox::{Say, To};
use crate::model::param_type::ParamType;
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

/// MAVLink's name for a storage type.
pub fn mav_type(ty: ParamType) -> MavParamType {
    match ty {
        ParamType::Real32 => MavParamType::MAV_PARAM_TYPE_REAL32,
        ParamType::Int8 => MavParamType::MAV_PARAM_TYPE_INT8,
        ParamType::Int16 => MavParamType::MAV_PARAM_TYPE_INT16,
        ParamType::Int32 => MavParamType::MAV_PARAM_TYPE_INT32,
    }
}

/// The value a PARAM_SET of `value` stores in a parameter of type `ty` (NaN when ArduPilot
/// would store nothing, which the range checks then refuse).
fn stored(ty: ParamType, value: f32) -> f64 {
    ty.store(value).unwrap_or(f64::NAN)
}

fn name_of(id: &mavlink::types::CharArray<16>) -> String {
    id.to_str().unwrap_or("").trim_end_matches('\0').to_string()
}

impl ParamTable {
    /// Takes the vehicle's parameters `next` (already validated): what every link is to be
    /// told when a fault or failure came or went, and the change for the physics.
    pub fn adopt(&mut self, next: Params) -> (Option<String>, Change) {
        let describe = |p: &Params| {
            let mut d = p.faults.describe();
            d.extend(p.sim.describe());
            d
        };
        let (before, after) = (describe(&self.params), describe(&next));
        let announce = (before != after).then(|| {
            if after.is_empty() {
                "Faults cleared".to_string()
            } else {
                format!("Fault injected: {}", after.join(", "))
            }
        });
        self.params = next.clone();
        (announce, Change::Vehicle(Box::new(next)))
    }

    /// PARAM_VALUE for index `i` (None past the end), typed as the parameter is stored, the
    /// value C-cast to a float (the encoding AUTOPILOT_VERSION advertises).
    pub fn value(&self, i: usize) -> Option<MavMessage> {
        self.value_as(i, None)
    }

    /// [`ParamTable::value`] under the name `asked` (an older name of [`ardupilot::ALIASES`]
    /// answers under that name, so a client waiting for it sees its answer).
    fn value_as(&self, i: usize, asked: Option<&str>) -> Option<MavMessage> {
        let (name, value, ty) = match SPECS.get(i) {
            Some(spec) => (spec.mav, (spec.get)(&self.params), spec.ty),
            None => {
                let a = AP_SPECS.get(i - SPECS.len())?;
                (a.name, (a.get)(&self.ap), a.ty)
            }
        };
        Some(MavMessage::PARAM_VALUE(PARAM_VALUE_DATA {
            param_value: value as f32,
            param_count: param_count() as u16,
            param_index: i as u16,
            param_id: asked.unwrap_or(name).into(),
            param_type: mav_type(ty),
        }))
    }

    /// Every PARAM_VALUE, in index order.
    pub fn list(&self) -> Vec<MavMessage> {
        (0..param_count()).filter_map(|i| self.value(i)).collect()
    }

    /// The answer to PARAM_REQUEST_READ (by index, or by name when the index is −1; an older
    /// name answers under the name asked).
    pub fn read(&self, r: &PARAM_REQUEST_READ_DATA) -> Option<MavMessage> {
        if r.param_index >= 0 {
            return self.value(Some(r.param_index as usize).filter(|i| *i < param_count())?);
        }
        let name = name_of(&r.param_id);
        let i = SPECS
            .iter()
            .position(|s| s.mav == name)
            .or_else(|| ardupilot::find(&name).map(|k| SPECS.len() + k))?;
        self.value_as(i, Some(&name))
    }

    /// PARAM_SET: applied if valid, refused with a reason otherwise; the value in force is
    /// echoed either way, typed as the parameter is stored. As ArduPilot takes a set, the
    /// parameter's own type decides and the message's `param_type` is not read; a value that
    /// is not an integer, for an integer parameter, is stored as `AP_Param::set_float` stores
    /// it ([`ParamType::store`]: 1.4 → 1). Unlike ArduPilot, a value outside the parameter's
    /// range (or NaN) is refused rather than stored.
    pub fn set(&mut self, p: &PARAM_SET_DATA) -> SetOutcome {
        let name = name_of(&p.param_id);
        if let Some(k) = ardupilot::find(&name) {
            let spec = &AP_SPECS[k];
            let x = stored(spec.ty, p.param_value);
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
                echo: self.value_as(SPECS.len() + k, Some(&name)),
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
        let x = stored(spec.ty, p.param_value);
        let (mut refused, mut announce, mut change) = (None, None, Change::None);
        if READ_ONLY.contains(&spec.mav) {
            refused = Some("read-only while running".to_string());
        } else {
            let mut next = self.params.clone();
            match next.set(spec.mav, x) {
                Ok(()) => (announce, change) = self.adopt(next),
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

    fn typed(o: &SetOutcome) -> (String, f32, MavParamType) {
        match &o.echo {
            Some(MavMessage::PARAM_VALUE(v)) => (
                v.param_id.to_str().unwrap().to_string(),
                v.param_value,
                v.param_type,
            ),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn integers_are_typed_and_stored_as_ardupilot_stores_them() {
        use MavParamType::*;
        let mut t = ParamTable {
            params: Params::default(),
            ap: ApValues::new(1, 5.0, 2200.0),
        };
        let o = t.set(&set("FENCE_ACTION", 1.4));
        assert_eq!(typed(&o), ("FENCE_ACTION".into(), 1.0, MAV_PARAM_TYPE_INT8));
        let o = t.set(&set("ARMING_CHECK", 0.95));
        assert_eq!(
            typed(&o).1,
            0.0,
            "0.95 + 0.01 truncates to 0, as on ArduCopter"
        );
        assert!(!t.ap.safety.arming_check);
        // The message's param_type is not read: the parameter's own type decides.
        let mut p = set("LAND_SPEED", 70.6);
        p.param_type = MAV_PARAM_TYPE_INT32;
        assert_eq!(
            typed(&t.set(&p)),
            ("LAND_SPEED".into(), 70.0, MAV_PARAM_TYPE_INT16)
        );
        // Our own: a count stored as an integer, a physical quantity as it came.
        let o = t.set(&set("BATT_CELLS", 2.6));
        assert_eq!(typed(&o), ("BATT_CELLS".into(), 2.0, MAV_PARAM_TYPE_INT8));
        assert_eq!(t.params.battery.cells, 2);
        assert_eq!(
            typed(&t.set(&set("VEH_MASS", 0.95))).2,
            MAV_PARAM_TYPE_REAL32
        );
        // Older names: found, answered under the name asked.
        let o = t.set(&set("SYSID_THISMAV", 9.0));
        assert_eq!(
            typed(&o),
            ("SYSID_THISMAV".into(), 1.0, MAV_PARAM_TYPE_INT16)
        );
        assert!(o.refused.unwrap().contains("read-only"));
        let r = t.read(&PARAM_REQUEST_READ_DATA {
            param_index: -1,
            target_system: 1,
            target_component: 1,
            param_id: "SYSID_THISMAV".into(),
        });
        assert!(matches!(r, Some(MavMessage::PARAM_VALUE(v)) if v.param_value == 1.0));
    }
}
