//! The vehicle's flight logic: arming, modes, manual input, guidance targets and mission
//! execution. Pure (no I/O, no clock): [`Flight::step`] runs once per physics step and returns the
//! actuator command; what happened is queued as [`FlightEvent`]s.

use nalgebra::Vector3;

use super::mode::Mode;
use super::safety::{self, Alarm, Monitor, Safety};
use super::trajectory::{Limits, Trajectory, LAND_ALT_LOW_M};
use crate::control::{Controller6, Setpoint};
use crate::model::{Command, Vehicle};

pub use super::flight_io::{FlightEvent, ManualInput, Refusal};
pub use super::nav::{Fence, MissionEntry, MissionState, NavItem, RTL_ALT_M};
pub use super::sequence::Sequence;

mod ekf;
mod mission;

pub use ekf::Nav;

/// Flight logic state.
#[derive(Debug, Clone)]
pub struct Flight {
    /// Current mode.
    pub mode: Mode,
    /// Armed.
    pub armed: bool,
    /// Controller.
    pub controller: Controller6,
    /// Manual fractions (thrust, roll, pitch, yaw).
    pub manual: [f64; 4],
    /// Where the vehicle is going.
    pub goal: Setpoint,
    /// The moving reference the controller tracks (from `trajectory`).
    pub reference: Setpoint,
    /// The jerk-limited trajectory toward `goal`.
    pub trajectory: Trajectory,
    /// Reference speed limits.
    pub limits: Limits,
    /// Lowest altitude of the return to launch, m.
    pub rtl_alt_m: f64,
    /// Bounds on position targets, and the geofence's settings.
    pub fence: Fence,
    /// The uploaded fence's polygons and circles (applied with `FENCE_TYPE` bit 4).
    pub shapes: std::sync::Arc<super::geofence::Shapes>,
    /// Rally points, north, east and altitude above home, m: RTL goes to the nearest.
    pub rally: std::sync::Arc<[[f64; 3]]>,
    /// Crash check and battery failsafe settings.
    pub safety: Safety,
    monitor: Monitor,
    /// The mission and the progress through it.
    pub mission: Sequence,
    /// Events since the last drain.
    pub events: Vec<FlightEvent>,
    /// What the estimate offers (a position, its variances), as the sensors report it.
    pub nav: Nav,
    ekf_check: ekf::EkfCheck,
    landing: bool,
    landed_for: f64,
    time: f64,
}

impl Flight {
    /// Disarmed in STABILIZE, holding nothing, with the crash check and battery failsafe
    /// `safety`.
    pub fn new(controller: Controller6, safety: Safety) -> Self {
        Flight {
            mode: Mode::Stabilize,
            armed: false,
            controller,
            manual: [0.0; 4],
            goal: Setpoint::hold(Vector3::zeros(), 0.0),
            reference: Setpoint::hold(Vector3::zeros(), 0.0),
            trajectory: Trajectory::default(),
            limits: Limits::default(),
            rtl_alt_m: RTL_ALT_M,
            fence: Fence::default(),
            shapes: Default::default(),
            rally: std::sync::Arc::from(Vec::new()),
            safety,
            monitor: Monitor::default(),
            mission: Sequence::default(),
            events: Vec::new(),
            nav: Nav::default(),
            ekf_check: ekf::EkfCheck::default(),
            landing: false,
            landed_for: 0.0,
            time: 0.0,
        }
    }

    /// Sequence number of the current mission item (0 when there is none).
    pub fn current_seq(&self) -> u16 {
        self.mission.current_seq()
    }

    /// Whether a landing is in progress.
    pub fn is_landing(&self) -> bool {
        self.armed && self.landing
    }

    /// Whether the vehicle is flying (armed and not resting on the ground).
    pub fn in_air(&self, v: &Vehicle) -> bool {
        self.armed && !v.landed
    }

    /// Arms or disarms. Disarming in the air needs `force`.
    pub fn arm(&mut self, arm: bool, force: bool, v: &Vehicle) -> Result<(), Refusal> {
        if arm == self.armed {
            return Ok(());
        }
        if arm {
            if !force && self.mode.requires_position() && !self.nav.position {
                let why = "Need 3D Fix";
                self.events.push(FlightEvent::PreArm(why));
                return Err(Refusal::PreArm(why));
            }
            if !force {
                let p = v.state.p_n;
                let inside = self.inside_fence(&[p.x, p.y, p.z]);
                if let Some(why) = safety::pre_arm(&self.safety, self.fence.enabled && !inside, v) {
                    self.events.push(FlightEvent::PreArm(why));
                    return Err(Refusal::PreArm(why));
                }
            }
            self.armed = true;
            self.manual[0] = 0.0;
            self.hold_here(v);
            self.events.push(FlightEvent::Armed);
        } else {
            if self.in_air(v) && !force {
                return Err(Refusal::Denied);
            }
            self.disarm("command");
        }
        Ok(())
    }

    fn disarm(&mut self, why: &'static str) {
        self.armed = false;
        self.landing = false;
        self.monitor.disarmed();
        self.reset_ekf_check();
        self.events.push(FlightEvent::Disarmed(why));
    }

    fn hold_here(&mut self, v: &Vehicle) {
        let (_, _, yaw) = v.state.euler();
        self.reference = Setpoint::hold(v.state.p_n, yaw);
        self.trajectory = Trajectory::at_rest(v.state.p_n);
        self.goal = self.reference;
    }

    /// Whether the uploaded zones admit `p` (NED from home, m): always with `FENCE_TYPE`'s
    /// polygon bit off or no zones.
    fn shapes_admit(&self, p: &[f64; 3]) -> bool {
        self.fence.types & super::nav::FENCE_POLYGON == 0 || self.shapes.admits([p[0], p[1]])
    }

    /// Whether the vehicle at `p` is inside the fence: ceiling, circle and zones as
    /// `FENCE_TYPE` selects them.
    fn inside_fence(&self, p: &[f64; 3]) -> bool {
        self.fence.inside(p) && self.shapes_admit(p)
    }

    /// Changes mode. AUTO needs a mission.
    pub fn set_mode(&mut self, mode: Mode, v: &Vehicle) -> Result<(), Refusal> {
        if mode == Mode::Auto && self.mission.entries.is_empty() {
            return Err(Refusal::Denied);
        }
        if mode == self.mode {
            return Ok(());
        }
        if self.armed && mode.requires_position() && !self.nav.position {
            return Err(Refusal::Denied); // ArduCopter: "requires position"
        }
        self.mode = mode;
        self.landing = false;
        self.hold_here(v);
        match mode {
            Mode::Land => self.start_landing(v, None),
            Mode::Rtl | Mode::SmartRtl => {
                let here = [v.state.p_n.x, v.state.p_n.y];
                let (to, rally_alt) = super::geofence::return_point(&self.rally, here);
                let alt = match rally_alt {
                    Some(a) => -a.max(self.rtl_alt_m),
                    None => v.state.p_n.z.min(-self.rtl_alt_m),
                };
                self.goal = Setpoint::hold(Vector3::new(to[0], to[1], alt), self.goal.yaw);
            }
            Mode::Auto => self.mission.activate(),
            _ => {}
        }
        if mode != Mode::Auto {
            self.mission.pause();
        }
        self.events.push(FlightEvent::ModeChanged(mode));
        Ok(())
    }

    fn start_landing(&mut self, v: &Vehicle, at: Option<[f64; 2]>) {
        self.landing = true;
        self.landed_for = 0.0;
        let [n, e] = at.unwrap_or([v.state.p_n.x, v.state.p_n.y]);
        // The goal lies below the ground so that the reference keeps descending until touchdown.
        self.goal = Setpoint::hold(Vector3::new(n, e, 1.0), self.goal.yaw);
    }

    /// Takes off to `alt_m` above home in GUIDED (switching to GUIDED if needed). Needs arming.
    pub fn takeoff(&mut self, alt_m: f64, v: &Vehicle) -> Result<(), Refusal> {
        if !(self.armed && alt_m.is_finite() && alt_m <= self.fence.alt_max_m) {
            return Err(Refusal::Denied);
        }
        if self.mode != Mode::Guided {
            self.set_mode(Mode::Guided, v)?;
        }
        self.goal = Setpoint::hold(
            Vector3::new(v.state.p_n.x, v.state.p_n.y, -alt_m),
            self.goal.yaw,
        );
        Ok(())
    }

    /// Flies to `pos_n` (NED) in GUIDED; `yaw` keeps the heading when `None`. Needs arming.
    pub fn goto(&mut self, pos_n: [f64; 3], yaw: Option<f64>, v: &Vehicle) -> Result<(), Refusal> {
        if !self.armed || !self.fence.contains(&pos_n) || !self.shapes_admit(&pos_n) {
            return Err(Refusal::Denied);
        }
        if self.mode != Mode::Guided {
            self.set_mode(Mode::Guided, v)?;
        }
        self.landing = false;
        self.goal = Setpoint::hold(Vector3::from(pos_n), yaw.unwrap_or(self.goal.yaw));
        Ok(())
    }

    /// Replaces the mission (entries for seq 1..).
    pub fn set_mission(&mut self, mission: Vec<MissionEntry>) {
        self.mission.replace(mission);
        if self.mission.entries.is_empty() && self.mode == Mode::Auto {
            self.mode = Mode::Loiter;
            self.events.push(FlightEvent::ModeChanged(Mode::Loiter));
        }
    }

    /// Makes item `seq` current.
    pub fn set_current(&mut self, seq: u16) -> Result<(), Refusal> {
        self.mission.set_current(seq, self.mode == Mode::Auto)?;
        self.events.push(FlightEvent::CurrentItem(seq));
        Ok(())
    }

    /// Starts the mission (from `first` if given) in AUTO. Needs arming and a mission.
    pub fn mission_start(&mut self, first: Option<u16>, v: &Vehicle) -> Result<(), Refusal> {
        if !self.armed || self.mission.entries.is_empty() {
            return Err(Refusal::Denied);
        }
        if let Some(s) = first {
            self.set_current(s)?;
        } else {
            self.mission.rewind_if_complete();
        }
        self.set_mode(Mode::Auto, v)?;
        self.mission.activate();
        Ok(())
    }

    /// Applies manual input fields that are present, clamped to their ranges.
    pub fn set_manual(&mut self, m: &ManualInput) {
        m.merge_into(&mut self.manual);
    }

    /// One physics step: updates guidance and mission, returns the actuator command.
    pub fn step(&mut self, v: &Vehicle, dt: f64) -> Command {
        self.time += dt;
        if !self.armed {
            return Command::default();
        }
        if let Some(a) = self.monitor.check(&self.safety, v, dt) {
            self.events.push(FlightEvent::Alarm(a));
            match a {
                Alarm::Crash => {
                    self.disarm("crash");
                    return Command::default();
                }
                Alarm::BatteryLow(act) | Alarm::BatteryCritical(act) => {
                    if let Some(m) = safety::mode_for(act, self.mode, self.landing) {
                        let _ = self.set_mode(m, v);
                    }
                }
                Alarm::Fence(_) | Alarm::Ekf | Alarm::EkfCleared => {}
            }
        }
        self.check_ekf(v, dt);
        if self.fence.enabled && !v.landed {
            let p = v.state.p_n;
            let inside = self.inside_fence(&[p.x, p.y, p.z]);
            if let Some(a) = self.monitor.check_fence(&self.fence, inside) {
                self.events.push(FlightEvent::Alarm(a));
                if let Alarm::Fence(act) = a {
                    if let Some(m) = safety::mode_for_fence(act, self.mode, self.landing) {
                        let _ = self.set_mode(m, v);
                    }
                }
            }
        }
        if !self.mode.uses_feedback() {
            return super::flight_io::manual_command(&self.manual, &v.params);
        }
        if self.mode == Mode::Auto {
            self.run_mission(v);
        }
        if self.mode.returns() && !self.landing {
            let d = self.goal.pos_n - v.state.p_n;
            if (d.x * d.x + d.y * d.y).sqrt() < 1.0 {
                let at = [self.goal.pos_n.x, self.goal.pos_n.y];
                self.start_landing(v, Some(at));
            }
        }
        let limits = if self.landing && -v.state.p_n.z < LAND_ALT_LOW_M {
            Limits {
                down: self.limits.land,
                ..self.limits
            }
        } else {
            self.limits
        };
        self.trajectory.step(&self.goal.pos_n, &limits, dt);
        let t = &self.trajectory;
        self.reference = Setpoint {
            pos_n: t.pos,
            vel_n: t.vel,
            acc_n: t.acc,
            jerk_n: t.jerk,
            yaw: self.goal.yaw,
        };
        if self.landing {
            self.check_touchdown(v, dt);
        }
        self.controller.control(&v.state, &self.reference)
    }

    fn check_touchdown(&mut self, v: &Vehicle, dt: f64) {
        if v.landed {
            self.landed_for += dt;
        } else {
            self.landed_for = 0.0;
        }
        if self.landed_for >= 1.0 {
            self.events.push(FlightEvent::Landed);
            if self.mode == Mode::Auto && self.mission.state == MissionState::Active {
                // The final LAND or RTL item is reached on touchdown.
                self.events
                    .push(FlightEvent::ItemReached(self.current_seq()));
                self.mission.complete();
                self.events.push(FlightEvent::MissionComplete);
            }
            self.disarm("landed");
        }
    }
}
