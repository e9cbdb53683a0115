//! Mission execution: what each mission item means to the flight logic, when it begins and
//! when it is reached.

use nalgebra::Vector3;

use super::{Flight, FlightEvent, MissionEntry, NavItem};
use crate::control::Setpoint;
use crate::model::Vehicle;

impl Flight {
    /// Flies the mission's current entry: begins it when it is new, and advances when it is
    /// reached (queuing the events a ground station follows).
    pub(super) fn run_mission(&mut self, v: &Vehicle) {
        let Some((entry, begins)) = self.mission.entry() else {
            return;
        };
        if begins {
            self.begin_item(&entry, v);
        }
        let reached = match entry.item {
            NavItem::Waypoint {
                pos_n,
                hold_s,
                radius_m,
            } => self.arrived(v, pos_n, radius_m, hold_s),
            NavItem::LoiterTime { pos_n, secs } => self.arrived(v, pos_n, 1.0, secs),
            NavItem::Takeoff { alt_m } => (-v.state.p_n.z - alt_m).abs() < 0.5,
            NavItem::Land { .. } => false,
            NavItem::ReturnToLaunch => {
                let d = self.goal.pos_n - v.state.p_n;
                if !self.landing && (d.x * d.x + d.y * d.y).sqrt() < 1.0 {
                    self.start_landing(v, Some([0.0, 0.0]));
                }
                false
            }
            NavItem::Skip { command } => {
                self.events.push(FlightEvent::Skipped(entry.seq, command));
                true
            }
            NavItem::ChangeSpeed { speed_m_s } => {
                if let Some(v) = speed_m_s {
                    self.limits.horizontal = v;
                }
                true
            }
            NavItem::Jump { .. } => true,
        };
        if reached {
            if !matches!(entry.item, NavItem::Skip { .. }) {
                self.events.push(FlightEvent::ItemReached(entry.seq));
            }
            let e = match self.mission.advance() {
                Some(seq) => FlightEvent::CurrentItem(seq),
                None => FlightEvent::MissionComplete, // holds at the last item's goal
            };
            self.events.push(e);
        }
    }

    /// Sets the guidance goal for an entry that begins.
    fn begin_item(&mut self, e: &MissionEntry, v: &Vehicle) {
        let yaw = self.goal.yaw;
        match e.item {
            NavItem::Waypoint { pos_n, .. } | NavItem::LoiterTime { pos_n, .. } => {
                self.goal = Setpoint::hold(Vector3::from(pos_n), yaw)
            }
            NavItem::Takeoff { alt_m } => {
                self.goal = Setpoint::hold(Vector3::new(v.state.p_n.x, v.state.p_n.y, -alt_m), yaw)
            }
            NavItem::Land { pos_n } => self.start_landing(v, pos_n),
            NavItem::ReturnToLaunch => {
                self.goal = Setpoint::hold(
                    Vector3::new(0.0, 0.0, v.state.p_n.z.min(-self.rtl_alt_m)),
                    yaw,
                )
            }
            NavItem::Skip { .. } | NavItem::ChangeSpeed { .. } | NavItem::Jump { .. } => {}
        }
    }

    /// Whether the vehicle has been within `radius` (m) of `pos_n` (NED, m) for `hold` s.
    fn arrived(&mut self, v: &Vehicle, pos_n: [f64; 3], radius: f64, hold: f64) -> bool {
        let within = (v.state.p_n - Vector3::from(pos_n)).norm() <= radius;
        self.mission.held(within, hold, self.time)
    }
}
