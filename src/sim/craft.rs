//! One simulated vehicle, the airframe with its flight logic and controller: what real time,
//! lock-step and replay all step.

use super::flight::Flight;
use super::port::Request;
use super::safety::Safety;
use crate::control::gains::resolve;
use crate::control::{Controller6, GainSpec};
use crate::model::{Disturbance, Params, Vehicle};

/// One simulated vehicle: the airframe and its flight logic.
#[derive(Debug, Clone)]
pub struct Craft {
    /// The airframe.
    pub vehicle: Vehicle,
    /// Its flight logic.
    pub flight: Flight,
}

impl Craft {
    /// A craft at rest at its home.
    pub fn new(params: Params) -> Craft {
        let safety = Safety::for_capacity(params.battery.capacity_mah);
        let flight = Flight::new(controller_for(&params), safety);
        Craft {
            flight,
            vehicle: Vehicle::new(params),
        }
    }

    /// One physics step of the flight logic and the airframe.
    pub fn step(&mut self) {
        self.step_with(&Disturbance::default());
    }

    /// One physics step with a disturbance acting.
    pub fn step_with(&mut self, dist: &Disturbance) {
        let dt = self.vehicle.dt();
        if !self.vehicle.is_finite() {
            return; // a numerical fault freezes this craft; the others fly on
        }
        let cmd = self.flight.step(&self.vehicle, dt);
        self.vehicle.step(&cmd, dist);
    }

    /// Applies a request (between steps); its verdict goes to its reply.
    pub fn handle(&mut self, r: Request) {
        let v = &self.vehicle;
        let f = &mut self.flight;
        match r {
            Request::Arm { arm, force, reply } => {
                reply.send(f.arm(arm, force, v));
            }
            Request::SetMode(m, reply) => {
                reply.send(f.set_mode(m, v));
            }
            Request::Takeoff(alt, reply) => {
                reply.send(f.takeoff(alt, v));
            }
            Request::Goto(p, yaw, reply) => {
                reply.send(f.goto(p, yaw, v));
            }
            Request::MissionStart(first, reply) => {
                reply.send(f.mission_start(first, v));
            }
            Request::SetCurrent(seq, reply) => {
                reply.send(f.set_current(seq));
            }
            Request::Mission(m) => f.set_mission(m),
            Request::Manual(m) => f.set_manual(&m),
            Request::Guidance(limits, rtl_alt_m, fence, safety) => {
                f.limits = limits;
                f.rtl_alt_m = rtl_alt_m;
                f.fence = fence;
                f.safety = safety;
            }
            Request::Params(p) => {
                f.controller = controller_for(&p);
                self.vehicle.set_params(*p);
            }
        }
    }
}

/// Builds the 6-DOF controller for `p` from its poles (block design).
pub fn controller_for(p: &Params) -> Controller6 {
    let k =
        resolve(&GainSpec::Computed, p).unwrap_or_else(|_| crate::control::gains::thesis_matlab());
    Controller6::new(k, p)
}
