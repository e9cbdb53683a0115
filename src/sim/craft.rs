//! One simulated vehicle, the airframe with its flight logic and controller: what real time,
//! lock-step and replay all step.

use super::flight::{Flight, Nav};
use super::port::Request;
use super::safety::Safety;
use super::sensors::Sensors;
use super::wind::{self, Gust};
use super::{Mode, Refusal};
use crate::control::gains::resolve;
use crate::control::{Controller6, GainSpec};
use crate::model::batch::Staged;
use crate::model::{Command, Disturbance, Params, Vehicle};

/// One simulated vehicle: the airframe, its sensors and its flight logic.
#[derive(Debug, Clone)]
pub struct Craft {
    /// The airframe.
    pub vehicle: Vehicle,
    /// Its flight logic.
    pub flight: Flight,
    /// Its sensors and the estimate the flight logic flies on (`None` with `SIM_TRUTH` 1:
    /// the exact state).
    pub sensors: Option<Box<Sensors>>,
    /// ArduPilot SITL's wind (`SIM_WIND_*`), once asked for.
    gust: Option<Box<Gust>>,
    /// Its index in a fleet (the sensors' and the gust's seeds add it).
    index: u64,
}

impl Craft {
    /// A craft at rest at its home.
    pub fn new(params: Params) -> Craft {
        Craft::in_fleet(params, 0)
    }

    /// Vehicle `index` of a fleet, at rest at its home.
    pub fn in_fleet(params: Params, index: u64) -> Craft {
        let safety = Safety::for_capacity(params.battery.capacity_mah);
        let flight = Flight::new(controller_for(&params), safety);
        let vehicle = Vehicle::new(params);
        let sensors = sensors_for(&vehicle, index);
        Craft {
            flight,
            vehicle,
            sensors,
            gust: None,
            index,
        }
    }

    /// A craft `height_m` above its home, off the ground, armed in LOITER (what the fleet
    /// benchmarks step). Its rotors start from rest, so it sags while they spin up (about 0.2 m
    /// with the default vehicle) and climbs back. Refused as arming or LOITER would refuse it.
    pub fn hovering(params: Params, height_m: f64) -> Result<Craft, Refusal> {
        let mut c = Craft::new(params);
        c.vehicle.state.p_n.z = -height_m;
        c.vehicle.landed = false;
        c.reset_sensors();
        c.flight.arm(true, false, &c.vehicle)?;
        c.flight.set_mode(Mode::Loiter, &c.vehicle)?;
        Ok(c)
    }

    /// Starts the sensors and the estimate afresh where the vehicle is (after its state was
    /// set by hand).
    pub fn reset_sensors(&mut self) {
        self.sensors = sensors_for(&self.vehicle, self.index);
    }

    /// What the sensors read and the estimate (the exact state without sensors).
    pub fn sensed(&self) -> crate::sim::sensors::readout::Sensed {
        match &self.sensors {
            Some(s) => s.sensed(&self.vehicle),
            None => crate::sim::sensors::truth(&self.vehicle),
        }
    }

    /// One physics step of the flight logic and the airframe.
    pub fn step(&mut self) {
        self.step_with(&Disturbance::default());
    }

    /// One physics step with a disturbance acting: the sensors measure, the flight logic
    /// decides on their estimate, the airframe moves.
    pub fn step_with(&mut self, dist: &Disturbance) {
        if let Some((cmd, d)) = self.decide(dist) {
            self.vehicle.step(&cmd, &d);
        }
    }

    /// The first half of [`Craft::step_with`], for the batched plant: the sensors measure, the
    /// flight logic decides, the wind blows; the vehicle with the command and the disturbance
    /// for its airframe's step (`None`: a numerical fault froze this craft).
    pub fn staged(&mut self) -> Option<Staged<'_>> {
        self.staged_with(&Disturbance::default())
    }

    /// [`Craft::staged`] with a disturbance acting (a scenario's wind, turbulence and pulses,
    /// to which the craft's own `SIM_WIND_*` adds): the first half of [`Craft::step_with`].
    pub fn staged_with(&mut self, dist: &Disturbance) -> Option<Staged<'_>> {
        let (cmd, d) = self.decide(dist)?;
        Some((&mut self.vehicle, cmd, d))
    }

    /// The command and the disturbance of this step (`None`: frozen by a numerical fault).
    fn decide(&mut self, dist: &Disturbance) -> Option<(Command, Disturbance)> {
        let dt = self.vehicle.dt();
        if !self.vehicle.is_finite() {
            return None; // a numerical fault freezes this craft; the others fly on
        }
        let cmd = match self.sensors.as_deref_mut() {
            None => self.flight.step(&self.vehicle, dt),
            Some(s) => {
                s.step(&self.vehicle, dt);
                let (v, f) = (&mut self.vehicle, &mut self.flight);
                on_estimate(v, s, f, |v, f| f.step(v, dt))
            }
        };
        if wind::any(&self.vehicle.params.sim) || self.gust.is_some() {
            let index = self.index;
            let g = self.gust.get_or_insert_with(|| {
                Box::new(Gust::new(
                    u64::from(self.vehicle.params.sim.seed).wrapping_add(index),
                ))
            });
            let mut d = *dist;
            d.wind_n += g.step(&self.vehicle.params.sim, dt);
            Some((cmd, d))
        } else {
            Some((cmd, *dist))
        }
    }

    /// Applies a request (between steps), on the estimate the flight logic flies on; its
    /// verdict goes to its reply.
    pub fn handle(&mut self, r: Request) {
        if let Request::Params(p) = r {
            self.flight.controller = controller_for(&p);
            self.set_airframe_params(*p);
            return;
        }
        match self.sensors.as_deref() {
            None => apply(&self.vehicle, &mut self.flight, r),
            Some(s) => on_estimate(&mut self.vehicle, s, &mut self.flight, |v, f| {
                apply(v, f, r)
            }),
        }
    }

    /// New parameters for the airframe and its sensors (validated; the controller kept): the
    /// sensors come or go when `SIM_TRUTH` changes.
    pub fn set_airframe_params(&mut self, p: Params) {
        let truth_changed = p.sim.is_truth() != self.vehicle.params.sim.is_truth();
        self.vehicle.set_params(p);
        if truth_changed {
            self.sensors = sensors_for(&self.vehicle, self.index);
            self.flight.nav = Nav::default();
        }
    }
}

/// The sensors of vehicle `index` built on `v`, unless its parameters ask for the truth.
fn sensors_for(v: &Vehicle, index: u64) -> Option<Box<Sensors>> {
    (!v.params.sim.is_truth()).then(|| Box::new(Sensors::new(v, index)))
}

/// Runs `f` with the vehicle's position, velocity and battery voltage replaced by what the
/// sensors estimate and measure (and the flight logic told what the estimate offers), then puts
/// the truth back.
fn on_estimate<T>(
    v: &mut Vehicle,
    s: &Sensors,
    flight: &mut Flight,
    f: impl FnOnce(&Vehicle, &mut Flight) -> T,
) -> T {
    flight.nav = Nav {
        position: s.has_position(v.time_s),
        ekf: s.ekf(),
    };
    let (p, vel, volts) = (v.state.p_n, v.state.v_n, v.battery.voltage);
    (v.state.p_n, v.state.v_n) = s.estimate(v);
    v.battery.voltage = f64::from(s.battery_voltage());
    let out = f(v, flight);
    v.state.p_n = p;
    v.state.v_n = vel;
    v.battery.voltage = volts;
    out
}

/// Applies a request other than new parameters to the flight logic of `v`.
fn apply(v: &Vehicle, f: &mut Flight, r: Request) {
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
        Request::Params(_) => {} // taken by `Craft::handle`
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
        // On the exact state it holds to a centimetre; on its estimate (a barometer with
        // 0.2 m of noise) to a few.
        for (truth, within) in [(1, 0.01), (0, 0.05)] {
            let mut p = Params::default();
            p.sim.truth = truth;
            let mut c = Craft::hovering(p, 5.0).expect("hovers");
            assert!(c.flight.armed && c.flight.mode == Mode::Loiter && !c.vehicle.landed);
            assert_eq!(c.sensors.is_none(), truth == 1);
            // Its rotors start from rest: it sags while they spin up, then climbs back.
            let mut z = Vec::new();
            for _ in 0..10_000 {
                c.step();
                z.push(c.vehicle.state.p_n.z);
            }
            let sag = z.iter().fold(0.0f64, |m, z| m.max(z + 5.0));
            assert!(sag > 0.0 && sag < 0.25, "sagged {sag} m");
            let after_5_s = z[5000..].iter().fold(0.0f64, |m, z| m.max((z + 5.0).abs()));
            assert!(
                after_5_s < within,
                "{after_5_s} m off after 5 s (truth {truth})"
            );
        }
    }
}
