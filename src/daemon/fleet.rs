//! The fleet the daemon flies: each vehicle's parameters and home, the endpoint groups that
//! reach them (MAVLink system ids are 8 bits: at most 250 vehicles per group), and one
//! protocol per vehicle.

use std::sync::mpsc::Sender;
use std::sync::Arc;
use std::time::Instant;

use tokio::sync::watch;

use super::{DaemonConfig, DaemonError};
use crate::link::protocol::Protocol;
use crate::link::vehicle::modes::Identity;
use crate::link::vehicle::physics::Physics;
use crate::link::wire::signing::Signer;
use crate::model::swarm::GROUP_VEHICLES;
use crate::model::Params;
use crate::sim::geo::Home;
use crate::sim::journal::PortJournal;
use crate::sim::port::{Addressed, Fleet};

/// The parameters of vehicle `i` of a fleet: vehicle 0 at home, the others where the
/// `[swarm]` layout puts them (by default 3 m apart toward East).
pub fn fleet_params(p: &Params, i: usize) -> Params {
    let mut q = p.clone();
    if i > 0 {
        let (lat, lon, _) = Home::of(p).to_global(p.swarm.offset(i));
        q.simulation.home_lat_deg = lat;
        q.simulation.home_lon_deg = lon;
    }
    q
}

/// Vehicles per endpoint group for a fleet whose first system id is `base_sysid`: 250, or fewer
/// so that no system id passes 254.
pub fn group_size(base_sysid: u8) -> usize {
    GROUP_VEHICLES.min(255usize.saturating_sub(base_sysid.max(1) as usize))
}

/// Endpoint groups a fleet of `n` from system id `base_sysid` needs (vehicle `i` is in group
/// `i / group_size`, with system id `base_sysid + i % group_size`).
pub fn groups_needed(n: usize, base_sysid: u8) -> usize {
    n.max(1).div_ceil(group_size(base_sysid))
}

/// The fleet's shape: how many vehicles, how many per group, how many groups.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shape {
    /// Vehicles (1 with SITL pairing).
    pub vehicles: usize,
    /// Vehicles per endpoint group.
    pub per: usize,
    /// Endpoint groups used.
    pub groups: usize,
}

impl Shape {
    /// The shape `cfg` asks for, checked against the `given` endpoint groups.
    pub fn of(cfg: &DaemonConfig, given: usize) -> Result<Shape, DaemonError> {
        let vehicles = if cfg.sitl.is_some() {
            1
        } else {
            cfg.vehicles.max(1)
        };
        let sysid = cfg.identity.sysid;
        let (per, groups) = (group_size(sysid), groups_needed(vehicles, sysid));
        if groups > given {
            return Err(DaemonError::Fleet {
                vehicles,
                sysid,
                need: groups,
                per,
                given,
            });
        }
        Ok(Shape {
            vehicles,
            per,
            groups,
        })
    }
}

/// One protocol per vehicle of `params`, started at `now`, with system ids by group, the
/// failsafe, the signer and the preloaded mission of `cfg`; with a `journal`, what goes
/// through their ports is written to it.
#[allow(clippy::too_many_arguments)]
pub fn protocols(
    cfg: &DaemonConfig,
    params: &[Params],
    per: usize,
    requests: &Sender<Addressed>,
    status: &watch::Receiver<Fleet>,
    signer: Option<&Arc<Signer>>,
    now: Instant,
    journal: Option<&Arc<dyn PortJournal>>,
) -> Result<Vec<Protocol>, DaemonError> {
    let port = |i| {
        let p = Physics::new(i, requests.clone(), status.clone());
        match journal {
            Some(j) => p.journaled(j.clone(), false),
            None => p,
        }
    };
    protocols_on(cfg, params, per, port, signer, now)
}

/// How much later each vehicle's telemetry schedule starts than the one before: a large
/// fleet's streams then do not all fall due at the same instant (5,000 vehicles spread over
/// 5 ms, about as building their protocols one after another spread them before), and a
/// replay starts them where they started.
pub const STAGGER: std::time::Duration = std::time::Duration::from_micros(1);

/// [`protocols`] with vehicle `i` reached through `port(i)`, its schedule starting `i` ×
/// [`STAGGER`] after `now`.
pub fn protocols_on(
    cfg: &DaemonConfig,
    params: &[Params],
    per: usize,
    port: impl Fn(usize) -> Physics,
    signer: Option<&Arc<Signer>>,
    now: Instant,
) -> Result<Vec<Protocol>, DaemonError> {
    let mut protos = Vec::with_capacity(params.len());
    for (i, p) in params.iter().enumerate() {
        let id = Identity {
            sysid: cfg.identity.sysid + (i % per) as u8,
            ..cfg.identity
        };
        let start = now + STAGGER * i as u32;
        let mut proto = Protocol::new(id, p.clone(), port(i), start);
        proto.set_failsafe(cfg.failsafe_s);
        if i > 0 {
            proto.emitter.unmeasured(); // the report is the first vehicle's
        }
        if let Some(s) = signer {
            proto.out.set_signer(s.clone());
        }
        if let Some(items) = &cfg.mission {
            let k =
                proto
                    .preload_mission(items.clone())
                    .map_err(|source| DaemonError::Mission {
                        sysid: id.sysid,
                        source,
                    })?;
            tracing::debug!("mission preloaded on system {}: {k} items", id.sysid);
        }
        protos.push(proto);
    }
    Ok(protos)
}
