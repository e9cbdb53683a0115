//! What the daemon is asked to fly and how: the vehicle, its identity and pacing, the fleet
//! size, mission, SITL pairing, record, failsafe, signing, the view in the browser, and the
//! bounds on what peers and records may take.

use mavlink::dialects::ardupilotmega::MISSION_ITEM_INT_DATA;

use crate::link::vehicle::modes::Identity;
use crate::link::wire::signing::SigningSetup;
use crate::model::Params;
use crate::sim::port::Pacing;
use crate::sitl::{ChannelMap, StepSize};

/// ArduPilot SITL drives the physics instead of the internal stepper.
#[derive(Debug)]
pub struct SitlSetup {
    /// The bound physics socket (UDP 9002 + 10·instance by default).
    pub socket: std::net::UdpSocket,
    /// PWM channel map.
    pub map: ChannelMap,
    /// Step-size policy.
    pub step: StepSize,
    /// Send `no_time_sync: 1` (SITL then runs as fast as we answer).
    pub no_time_sync: bool,
}

/// What the daemon flies and how.
#[derive(Debug)]
pub struct DaemonConfig {
    /// Vehicle parameters.
    pub params: Params,
    /// Identity on the link.
    pub identity: Identity,
    /// Pacing of the internal stepper (ignored with `sitl`).
    pub pacing: Pacing,
    /// Mission to preload.
    pub mission: Option<Vec<MISSION_ITEM_INT_DATA>>,
    /// Pair with ArduPilot SITL: its servo packets drive the physics.
    pub sitl: Option<SitlSetup>,
    /// Vehicles in the fleet (system ids `identity.sysid` onward; 1 with SITL).
    pub vehicles: usize,
    /// Record every sent and received frame to this `.tlog`.
    pub record: Option<std::path::PathBuf>,
    /// Ground-station link-loss failsafe time, s (0 = off); see [`Protocol::set_failsafe`].
    pub failsafe_s: f64,
    /// MAVLink 2 signing (off when `None`).
    pub signing: Option<SigningSetup>,
    /// Bounds on what peers and records may take.
    pub limits: Limits,
    /// Serve the view in the browser (`--web`).
    pub web: Option<WebSetup>,
}

impl DaemonConfig {
    /// One vehicle with `params` at `pacing`, the ArduPilot personality with system id 1, no
    /// mission, SITL, record, failsafe, signing or view, default limits: change what you need
    /// with struct update syntax.
    pub fn new(params: Params, pacing: Pacing) -> DaemonConfig {
        DaemonConfig {
            params,
            identity: Identity {
                sysid: 1,
                compid: 1,
                autopilot: crate::link::vehicle::modes::AutopilotKind::ArduPilot,
            },
            pacing,
            mission: None,
            sitl: None,
            vehicles: 1,
            record: None,
            failsafe_s: 0.0,
            signing: None,
            limits: Limits::default(),
            web: None,
        }
    }
}

/// The view in the browser.
#[derive(Debug)]
pub struct WebSetup {
    /// The bound socket.
    pub listener: std::net::TcpListener,
    /// The page may arm, disarm, change mode and take off (`--web-control`).
    pub control: bool,
    /// Who may use it: accepted hosts and origins, the control token, the most pages.
    pub access: crate::web::Access,
}

/// Bounds on what peers and records may take.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    /// Most peers one UDP socket serves (`--max-udp-peers`).
    pub max_udp_peers: usize,
    /// Largest `.tlog` file, bytes (`--record-max-mb`); recording stops there, said once.
    pub record_max_bytes: u64,
}

impl Default for Limits {
    fn default() -> Limits {
        Limits {
            max_udp_peers: crate::link::wire::udp::MAX_UDP_PEERS,
            record_max_bytes: DEFAULT_RECORD_MAX_MB * 1_000_000,
        }
    }
}

/// The default cap on a `.tlog`, MB (about 8 hours of one vehicle's default telemetry).
pub const DEFAULT_RECORD_MAX_MB: u64 = 1000;
