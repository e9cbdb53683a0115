//! The session a replay journal starts from (its header): the build that recorded it, the
//! vehicle's parameters, the fleet, the identity, the failsafe and the preloaded mission.

use mavlink::dialects::ardupilotmega::{MavMessage, MISSION_ITEM_INT_DATA};
use serde::{Deserialize, Serialize};

use super::super::DaemonConfig;
use crate::link::vehicle::modes::{AutopilotKind, Identity};
use crate::link::wire::codec;
use crate::model::Params;
use crate::sim::port::Pacing;

/// What a recorded session started from.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct Session {
    /// The coaxsim version that recorded it.
    pub version: String,
    /// The vehicle's parameter file, as TOML (every vehicle of a fleet derives from it).
    pub params_toml: String,
    /// Vehicles.
    pub vehicles: usize,
    /// Vehicles per endpoint group.
    pub per: usize,
    /// The first system id.
    pub sysid: u8,
    /// The component id.
    pub compid: u8,
    /// `ArduPilot` or `Generic`.
    pub autopilot: String,
    /// Ground-station link-loss failsafe, s.
    pub failsafe_s: f64,
    /// The preloaded mission's items, each a MAVLink 2 MISSION_ITEM_INT frame in hex.
    pub mission: Option<Vec<String>>,
    /// The pace it was flown at (real-time factor; `None`: as fast as possible).
    pub speedup: Option<f64>,
}

/// Why a session header cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum SessionError {
    /// Not the JSON a session is.
    #[error("the journal's header is not a session: {0}")]
    Json(#[from] serde_json::Error),
    /// The parameters do not load.
    #[error("the journal's parameters do not load: {0}")]
    Params(String),
    /// A mission item is not a MISSION_ITEM_INT frame.
    #[error("the journal's mission item {0} is not a MISSION_ITEM_INT frame")]
    Mission(usize),
    /// The fleet is not one the daemon flies.
    #[error("the journal's fleet is not one the daemon flies: {0}")]
    Fleet(String),
}

impl Session {
    /// The session `cfg` starts, with `per` vehicles per group.
    pub fn of(cfg: &DaemonConfig, per: usize) -> Session {
        let mission = cfg.mission.as_ref().map(|items| {
            items
                .iter()
                .map(|it| {
                    let m = MavMessage::MISSION_ITEM_INT(it.clone());
                    hex(&codec::encode(1, 1, 0, &m))
                })
                .collect()
        });
        Session {
            version: env!("CARGO_PKG_VERSION").to_string(),
            params_toml: toml::to_string(&cfg.params).unwrap_or_default(),
            vehicles: cfg.vehicles.max(1),
            per,
            sysid: cfg.identity.sysid,
            compid: cfg.identity.compid,
            autopilot: format!("{:?}", cfg.identity.autopilot),
            failsafe_s: cfg.failsafe_s,
            mission,
            speedup: match cfg.pacing {
                Pacing::Speedup(s) => Some(s),
                Pacing::Fast => None,
            },
        }
    }

    /// Reads a header, checking its fleet is one the daemon could have flown.
    pub fn parse(json: &str) -> Result<Session, SessionError> {
        let s: Session = serde_json::from_str(json)?;
        let max = crate::model::swarm::MAX_VEHICLES;
        if !(1..=max).contains(&s.vehicles) {
            return Err(SessionError::Fleet(format!(
                "{} vehicles (1 to {max})",
                s.vehicles
            )));
        }
        let per = super::super::fleet::group_size(s.sysid);
        if s.sysid == 0 || s.per != per {
            return Err(SessionError::Fleet(format!(
                "system id {} with {} vehicles per group (the daemon puts {per})",
                s.sysid, s.per
            )));
        }
        if !s.failsafe_s.is_finite() || s.failsafe_s < 0.0 {
            return Err(SessionError::Fleet(format!("failsafe {} s", s.failsafe_s)));
        }
        Ok(s)
    }

    /// The parameters it flew.
    pub fn params(&self) -> Result<Params, SessionError> {
        Params::from_toml(&self.params_toml).map_err(|e| SessionError::Params(e.to_string()))
    }

    /// The daemon configuration that flies it again with `params`, as fast as possible.
    pub fn config(&self, params: Params) -> Result<DaemonConfig, SessionError> {
        let mission = match &self.mission {
            None => None,
            Some(frames) => Some(
                frames
                    .iter()
                    .enumerate()
                    .map(|(i, h)| item(h).ok_or(SessionError::Mission(i)))
                    .collect::<Result<Vec<_>, _>>()?,
            ),
        };
        let autopilot = if self.autopilot == "Generic" {
            AutopilotKind::Generic
        } else {
            AutopilotKind::ArduPilot
        };
        Ok(DaemonConfig {
            identity: Identity {
                sysid: self.sysid,
                compid: self.compid,
                autopilot,
            },
            mission,
            vehicles: self.vehicles,
            failsafe_s: self.failsafe_s,
            ..DaemonConfig::new(params, Pacing::Fast)
        })
    }
}

fn hex(b: &[u8]) -> String {
    b.iter().map(|x| format!("{x:02x}")).collect()
}

fn item(h: &str) -> Option<MISSION_ITEM_INT_DATA> {
    let bytes: Option<Vec<u8>> = (0..h.len() / 2)
        .map(|i| u8::from_str_radix(h.get(2 * i..2 * i + 2)?, 16).ok())
        .collect();
    match codec::decode_frame(&bytes?)?.1 {
        MavMessage::MISSION_ITEM_INT(it) => Some(it),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_session_gives_back_the_parameters_and_mission_it_was_made_from() {
        let mut p = Params::default();
        p.vehicle.mass = 1.2345678901234567;
        p.simulation.home_lat_deg = 27.18123456789;
        let it = MISSION_ITEM_INT_DATA {
            x: 271812345,
            y: -810987654,
            z: 12.5,
            seq: 1,
            ..Default::default()
        };
        let cfg = DaemonConfig {
            mission: Some(vec![it.clone()]),
            vehicles: 3,
            failsafe_s: 5.0,
            ..DaemonConfig::new(p.clone(), Pacing::Speedup(1.0))
        };
        let s = Session::of(&cfg, 250);
        let back = Session::parse(&serde_json::to_string(&s).expect("json")).expect("parse");
        for bad in [
            Session {
                vehicles: 0,
                ..s.clone()
            },
            Session {
                per: 0,
                ..s.clone()
            },
            Session {
                sysid: 0,
                ..s.clone()
            },
            Session {
                failsafe_s: f64::NAN,
                ..s.clone()
            },
        ] {
            let text = serde_json::to_string(&bad)
                .expect("json")
                .replace("NaN", "null");
            assert!(Session::parse(&text).is_err(), "{bad:?}");
        }
        assert_eq!(back, s);
        assert_eq!(back.params().expect("params"), p);
        let again = back.config(p).expect("config");
        assert_eq!(again.mission, Some(vec![it]));
        assert_eq!((again.vehicles, again.failsafe_s), (3, 5.0));
    }
}
