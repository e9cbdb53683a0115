//! Replays stepped together: the replays of a group take each step side by side, their 6-DOF
//! airframes moved by the batched plant ([`crate::model::batch`]) four at a time. Each replay
//! gives the rows and ends in the plant it gives alone, to the bit (the batched plant's
//! promise); a replay that ends early (a numerical fault, ground contact) drops out and the
//! others fly on.

use super::load::Scenario;
use super::run::{Due, Replay, Row};
use super::subject::Subject;
use crate::model::batch::{self, Width};
use crate::sim::Plant;

/// One replay of the group, and the step it is in.
struct Member<'a, S, F> {
    replay: Replay<'a, 'static, S, F>,
    /// The current step's first half, between [`Replay::before`] and [`Replay::after`].
    due: Option<Due>,
    done: bool,
}

/// Flies every scenario of `scs` (its subject made by `make`, its rows to the sink of the same
/// index) side by side to their ends; returns the final plants in order.
pub(super) fn fly_together<S: Subject, F: FnMut(&Row)>(
    scs: &[Scenario],
    make: impl Fn(&Scenario) -> S,
    sinks: impl IntoIterator<Item = F>,
) -> Vec<Plant> {
    let mut group: Vec<Member<'_, S, F>> = scs
        .iter()
        .zip(sinks)
        .map(|(sc, sink)| Member {
            replay: Replay::new(sc, make(sc), sink, None),
            due: None,
            done: false,
        })
        .collect();
    while group.iter().any(|m| !m.done) {
        for m in group.iter_mut().filter(|m| !m.done) {
            m.due = m.replay.before();
            m.done = m.due.is_none();
        }
        // The last step of a replay moves a copy (in `after`), not the replay's subject.
        batch::step_all(&mut group, Width::auto(), |m| {
            let dist = m.due.as_ref().filter(|d| !d.last)?.dist;
            let (s, tl) = m.replay.subject();
            s.staged(tl, &dist)
        });
        for m in &mut group {
            if let Some(due) = m.due.take() {
                m.done = m.replay.after(&due);
            }
        }
    }
    group
        .into_iter()
        .map(|m| m.replay.into_subject().into_plant())
        .collect()
}
