//! One simulated vehicle, the airframe with its flight logic and controller: what real time,
//! lock-step and replay all step.

use super::flight::Flight;
use super::port::Request;
use super::safety::Safety;
use super::{Mode, Refusal};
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

    /// A craft `height_m` above its home, off the ground, armed in LOITER (what the fleet
    /// benchmarks step). Its rotors start from rest, so it sags while they spin up (about 0.2 m
    /// with the default vehicle) and climbs back. Refused as arming or LOITER would refuse it.
    pub fn hovering(params: Params, height_m: f64) -> Result<Craft, Refusal> {
        let mut c = Craft::new(params);
        c.vehicle.state.p_n.z = -height_m;
        c.vehicle.landed = false;
        c.flight.arm(true, false, &c.vehicle)?;
        c.flight.set_mode(Mode::Loiter, &c.vehicle)?;
        Ok(c)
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
            Request::Plan(shapes, rally) => {
                f.shapes = shapes;
                f.rally = rally;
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_hovering_craft_is_armed_in_loiter_off_the_ground_and_holds_its_height() {
        let mut c = Craft::hovering(Params::default(), 5.0).expect("hovers");
        assert!(c.flight.armed && c.flight.mode == Mode::Loiter && !c.vehicle.landed);
        // Its rotors start from rest: it sags while they spin up, then climbs back.
        let mut z = Vec::new();
        for _ in 0..10_000 {
            c.step();
            z.push(c.vehicle.state.p_n.z);
        }
        let sag = z.iter().fold(0.0f64, |m, z| m.max(z + 5.0));
        assert!(sag > 0.0 && sag < 0.25, "sagged {sag} m");
        let after_5_s = z[5000..].iter().fold(0.0f64, |m, z| m.max((z + 5.0).abs()));
        assert!(after_5_s < 0.01, "{after_5_s} m off after 5 s");
    }
}
