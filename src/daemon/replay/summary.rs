//! What a flight replay reports: the check against the record, the figures of merit of each
//! vehicle, and those of the changed flight with their differences. `coaxsim replay` writes it
//! to `summary.json` (with its files and wall time) and the Python package returns it.

use serde_json::{json, Value};

use super::merit::difference;
use super::FlightReplay;

impl FlightReplay {
    /// The summary; `with`: how the changed flight was changed (shown beside its figures).
    pub fn summary(&self, with: &str) -> Value {
        let cut = self.recording.journal.cut.as_ref();
        let vehicles = &self.recorded.merits;
        let first = vehicles.first();
        json!({
            "kind": "flight",
            "recorded_by": self.recording.session.version,
            "vehicles": self.recording.session.vehicles,
            "sim_time_s": first.map_or(0.0, |m| m.duration_s),
            "steps": self.recorded.steps,
            "identical": self.identical(),
            "frames_compared": self.comparison.compared,
            "frames_recorded": self.comparison.recorded,
            "frames_replayed": self.comparison.replayed,
            "divergence": self.comparison.divergence,
            "physics_departures": self.recorded.problems,
            "record_cut": cut.map(|c| json!({"offset": c.offset, "records": c.records, "why": c.why})),
            "metrics": first,
            "metrics_per_vehicle": if vehicles.len() > 1 { json!(vehicles) } else { Value::Null },
            "changed": self.changed.as_ref().map(|c| json!({
                "with": with,
                "metrics": c.merits.first(),
                "difference": match (first, c.merits.first()) {
                    (Some(a), Some(b)) => difference(a, b),
                    _ => Value::Null,
                },
                "physics_departures": c.problems,
            })),
        })
    }

    /// One line: `replay identical: N frames`, or where it first departed from the record.
    pub fn verdict(&self) -> String {
        if self.identical() {
            format!("replay identical: {} frames", self.comparison.compared)
        } else if let Some(d) = &self.comparison.divergence {
            format!(
                "replay diverged at frame {} (t = {:.3} s, system {}): {} {}: recorded {}, replayed {}",
                d.frame, d.t_s, d.sysid, d.message, d.field, d.recorded, d.replayed
            )
        } else {
            format!(
                "replay diverged: the physics departed from the record: {}",
                self.recorded.problems.join("; ")
            )
        }
    }
}
