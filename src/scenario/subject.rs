//! What a scenario steps: a plant under the thesis's state feedback (or manual input), or a
//! craft flying a mission with the daemon's flight logic. One loop ([`super::run`]) drives
//! either through this interface.

use super::format::ControlTiming;
use super::timeline::Timeline;
use crate::model::batch::Staged;
use crate::model::{Disturbance, Params};
use crate::sim::craft::Craft;
use crate::sim::{Feedback, Plant, Sample, Snapshot};

/// A vehicle a scenario steps.
pub trait Subject: Clone {
    /// Takes new parameters (from a `set` event).
    fn set_params(&mut self, p: Params);
    /// Altitude above home, m (for ground contact).
    fn altitude(&self) -> f64;
    /// Whether the state is finite.
    fn is_finite(&self) -> bool;
    /// The state now, with the inputs of the last step.
    fn snapshot(&self) -> Snapshot;
    /// Applies the inputs of the last step to `s`.
    fn inputs_to(&self, s: &mut Snapshot);
    /// The state now for the figures of merit (cheaper than a snapshot: no derived figures).
    fn sample(&self) -> Sample;
    /// Applies the thrust and gimbal of the last step to `s`.
    fn sample_inputs(&self, s: &mut Sample);
    /// The mode label of a row taken now.
    fn mode(&self, tl: &Timeline) -> &'static str;
    /// One step of dt under `dist`, driven as the timeline says.
    fn advance(&mut self, tl: &Timeline, dist: &Disturbance) {
        if let Some((v, cmd, d)) = self.staged(tl, dist) {
            v.step(&cmd, &d);
        }
    }
    /// [`Subject::advance`] for the batched plant ([`crate::model::batch`]): everything of
    /// the step before a 6-DOF airframe moves, and that airframe with its command and
    /// disturbance; `None` when the step is already whole (a planar plant, a frozen craft).
    fn staged(&mut self, tl: &Timeline, dist: &Disturbance) -> Option<Staged<'_>>;
    /// The plant it ends as.
    fn into_plant(self) -> Plant;
}

/// A plant (planar or 6-DOF) under state feedback toward the timeline's setpoint, or its manual
/// command; the feedback held over a step or re-evaluated in every stage.
#[derive(Debug, Clone)]
pub struct Controlled {
    /// The plant.
    pub plant: Plant,
    /// Its state feedback.
    pub fb: Feedback,
    /// When the feedback is evaluated.
    pub timing: ControlTiming,
}

impl Subject for Controlled {
    fn set_params(&mut self, p: Params) {
        self.plant.set_params(p);
    }
    fn altitude(&self) -> f64 {
        self.plant.altitude()
    }
    fn is_finite(&self) -> bool {
        self.plant.is_finite()
    }
    fn snapshot(&self) -> Snapshot {
        self.plant.snapshot()
    }
    fn inputs_to(&self, s: &mut Snapshot) {
        self.plant.inputs().apply_to(s);
    }
    fn sample(&self) -> Sample {
        self.plant.sample()
    }
    fn sample_inputs(&self, s: &mut Sample) {
        (s.thrust, s.gimbal) = self.plant.thrust_gimbal();
    }
    fn mode(&self, tl: &Timeline) -> &'static str {
        if tl.feedback_on {
            "feedback"
        } else {
            "manual"
        }
    }
    fn staged(&mut self, tl: &Timeline, dist: &Disturbance) -> Option<Staged<'_>> {
        if let Plant::Planar(_) = self.plant {
            if !tl.feedback_on {
                self.plant.step(&tl.manual, dist);
            } else if self.timing == ControlTiming::Continuous {
                self.plant.step_continuous(&self.fb, &tl.sp, dist);
            } else {
                let cmd = self.plant.feedback_command(&self.fb, &tl.sp);
                self.plant.step(&cmd, dist);
            }
            return None;
        }
        // A 6-DOF plant holds the feedback over the step under either timing.
        let cmd = if tl.feedback_on {
            self.plant.feedback_command(&self.fb, &tl.sp)
        } else {
            tl.manual
        };
        match &mut self.plant {
            Plant::SixDof(v) => Some((&mut **v, cmd, *dist)),
            Plant::Planar(_) => None,
        }
    }
    fn into_plant(self) -> Plant {
        self.plant
    }
}

/// A craft flying its mission in AUTO; the timeline's disturbances act on it.
impl Subject for Craft {
    fn set_params(&mut self, p: Params) {
        self.set_airframe_params(p);
    }
    fn altitude(&self) -> f64 {
        -self.vehicle.state.p_n.z
    }
    fn is_finite(&self) -> bool {
        self.vehicle.is_finite()
    }
    fn snapshot(&self) -> Snapshot {
        Plant::snapshot_of(&self.vehicle)
    }
    fn inputs_to(&self, s: &mut Snapshot) {
        Plant::inputs_of(&self.vehicle).apply_to(s);
    }
    fn sample(&self) -> Sample {
        Sample::from(&Plant::snapshot_of(&self.vehicle))
    }
    fn sample_inputs(&self, s: &mut Sample) {
        let i = Plant::inputs_of(&self.vehicle);
        (s.thrust, s.gimbal) = (i.thrust, i.gimbal);
    }
    fn mode(&self, _: &Timeline) -> &'static str {
        if self.flight.armed {
            self.flight.mode.name()
        } else {
            "DISARMED"
        }
    }
    fn staged(&mut self, _: &Timeline, dist: &Disturbance) -> Option<Staged<'_>> {
        // Nobody reads a replay's flight events: dropped before they pile up.
        self.flight.events.clear();
        self.staged_with(dist)
    }
    fn into_plant(self) -> Plant {
        Plant::SixDof(Box::new(self.vehicle))
    }
}
