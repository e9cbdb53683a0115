//! What the page receives over its WebSocket: each vehicle's state as JSON, NED metres from
//! the scene's origin (the first vehicle's home), angles in radians.

use serde::Serialize;

use crate::sim::port::Status;

/// One vehicle in one frame.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct VehicleFrame {
    /// System id.
    pub id: u8,
    /// Simulated time, s.
    pub t: f64,
    /// Position, NED from the scene's origin (the first vehicle's home), m.
    pub pos: [f64; 3],
    /// Where the guidance flies to, NED from the scene's origin, m.
    pub target: [f64; 3],
    /// Velocity, NED, m/s.
    pub vel: [f64; 3],
    /// Roll, pitch, yaw (ZYX), rad.
    pub euler: [f64; 3],
    /// Total thrust, N.
    pub thrust: f64,
    /// Gimbal roll and pitch, rad.
    pub gimbal: [f64; 2],
    /// Rotor speeds (upper, lower), rpm.
    pub rpm: [f64; 2],
    /// On the ground.
    pub landed: bool,
    /// Battery voltage, V.
    pub batt_v: f64,
    /// Battery remaining, %.
    pub batt_pct: f64,
    /// Flight mode (ArduCopter's name), or EXTERNAL when ArduPilot flies it.
    pub mode: &'static str,
    /// Armed.
    pub armed: bool,
    /// Current mission item.
    pub seq: u16,
    /// Real-time factor of the physics.
    pub rtf: f64,
    /// The mission's waypoints, NED from the scene's origin, m: sent when they change.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub waypoints: Option<Vec<[f64; 3]>>,
}

/// A vehicle's frame from its status; `offset` (NED, m) moves its home to the scene's origin.
pub fn vehicle(id: u8, s: &Status, offset: [f64; 3]) -> VehicleFrame {
    let n = &s.snap;
    let shift = |p: [f64; 3]| [p[0] + offset[0], p[1] + offset[1], p[2] + offset[2]];
    // Nothing that is not finite reaches the page (JSON has no NaN): a frozen vehicle shows 0.
    let fin = |x: f64| if x.is_finite() { x } else { 0.0 };
    let f3 = |p: [f64; 3]| p.map(fin);
    VehicleFrame {
        id,
        t: fin(n.t),
        pos: f3(shift(n.pos_n)),
        target: f3(shift(s.target_n)),
        vel: f3(n.vel_n),
        euler: f3(n.euler),
        thrust: fin(n.thrust),
        gimbal: n.gimbal.map(fin),
        rpm: n.rpm.map(fin),
        landed: n.landed,
        batt_v: fin(n.batt_voltage),
        batt_pct: fin(n.batt_remaining),
        mode: if s.external {
            "EXTERNAL"
        } else {
            s.mode.name()
        },
        armed: s.armed,
        seq: s.mission_seq,
        rtf: fin(s.realtime_factor),
        waypoints: None,
    }
}

/// A whole frame, as sent.
#[derive(Debug, Serialize)]
pub struct Frame<'a> {
    /// Every vehicle.
    pub vehicles: &'a [VehicleFrame],
}
