//! A body at rest, remembered exactly: when a step leaves the rigid-body state bit for bit
//! where it was (a vehicle standing on the ground with its rotors still is such a fixed point),
//! the next step from the same state under the same loads, step and constants gives that state
//! again, so it need not be integrated. Nothing is approximated: the step is a pure function of
//! what the key holds, compared bit for bit (`-0.0` and `0.0` differ), so a resting vehicle gets
//! the same bits as one integrated every step; physics engines call this putting a body to
//! sleep, and here it wakes the moment any input bit changes.

use super::rigid::{BodyLoads, RigidModel, RigidState};

/// Words of the key: state 13, loads 16, step 1, model constants 10, and a spare zero.
const KEY: usize = 41;

/// Everything the rigid-body step and its end-state evaluation depend on, as bits.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Key([u64; KEY]);

impl Key {
    /// The key of a step of `model` from `s` under `loads` for `dt` s.
    pub fn of(model: &RigidModel, s: &RigidState, loads: &BodyLoads, dt: f64) -> Key {
        let [px, py, pz, vx, vy, vz, qw, qx, qy, qz, wx, wy, wz] = state_words(s);
        let l = loads;
        let i = &model.inertia;
        let vals: [f64; KEY] = [
            px,
            py,
            pz,
            vx,
            vy,
            vz,
            qw,
            qx,
            qy,
            qz,
            wx,
            wy,
            wz,
            l.f_b.x,
            l.f_b.y,
            l.f_b.z,
            l.tau_b.x,
            l.tau_b.y,
            l.tau_b.z,
            l.force_n.x,
            l.force_n.y,
            l.force_n.z,
            l.wind_n.x,
            l.wind_n.y,
            l.wind_n.z,
            l.inv_inertia.x,
            l.inv_inertia.y,
            l.inv_inertia.z,
            l.inv_m,
            dt,
            model.m,
            i.x,
            i.y,
            i.z,
            model.d,
            model.g,
            model.cd,
            model.cr,
            model.mu,
            f64::from(u8::from(model.ground)),
            0.0,
        ];
        let mut bits = [0u64; KEY];
        for (b, v) in bits.iter_mut().zip(vals) {
            *b = v.to_bits();
        }
        Key(bits)
    }
}

/// The 13 numbers of a rigid-body state.
fn state_words(s: &RigidState) -> [f64; 13] {
    let q = &s.q_nb;
    [
        s.p_n.x, s.p_n.y, s.p_n.z, s.v_n.x, s.v_n.y, s.v_n.z, q.w, q.i, q.j, q.k, s.w_b.x, s.w_b.y,
        s.w_b.z,
    ]
}

/// Whether `a` and `b` are the same state bit for bit.
pub fn same_bits(a: &RigidState, b: &RigidState) -> bool {
    state_words(a)
        .iter()
        .zip(state_words(b))
        .all(|(x, y)| x.to_bits() == y.to_bits())
}

/// A step that left the state where it was: its key and the ground normal force (N) at the
/// state (the end-state acceleration follows from the state and the loads).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rest {
    /// What the step took.
    pub key: Key,
    /// Ground normal force at the state, N.
    pub normal_n: f64,
}

/// [`RigidModel::step_loads`] from `s`, taken from `memo` when it holds this very step of a
/// body at rest, and kept in it when the step leaves the body where it was; with the end
/// state's ground normal force (N) when it was evaluated for the memo (`None`: not evaluated,
/// the caller evaluates it if it needs it). The key is formed only for a body that was at rest
/// or has just come to rest: a flying one pays one comparison of its state.
#[inline]
pub fn step(
    memo: &mut Option<Box<Rest>>,
    model: &RigidModel,
    s: &RigidState,
    loads: &BodyLoads,
    dt: f64,
) -> (RigidState, Option<f64>) {
    let (key, recalled) = recall(memo, model, s, loads, dt);
    if let Some(normal_n) = recalled {
        return (*s, Some(normal_n)); // the step would give this state again
    }
    let next = model.step_loads(s, loads, dt);
    let normal_n = remember(memo, key, model, s, loads, dt, &next);
    (next, normal_n)
}

/// The first half of [`step`]: the key of this step (formed only when `memo` holds one) and,
/// when the memo holds this very step, the ground normal force at the state, N (the step
/// would leave the body where it is).
#[inline]
pub fn recall(
    memo: &Option<Box<Rest>>,
    model: &RigidModel,
    s: &RigidState,
    loads: &BodyLoads,
    dt: f64,
) -> (Option<Key>, Option<f64>) {
    let key = memo.as_ref().map(|_| Key::of(model, s, loads, dt));
    match (memo.as_deref(), key.as_ref()) {
        (Some(r), Some(k)) if r.key == *k => (key, Some(r.normal_n)),
        _ => (key, None),
    }
}

/// The second half of [`step`], after the body was stepped from `s` to `next`: keeps the step
/// in `memo` when it left the body where it was (and returns the normal force then, N),
/// forgets the memo otherwise.
#[inline]
pub fn remember(
    memo: &mut Option<Box<Rest>>,
    key: Option<Key>,
    model: &RigidModel,
    s: &RigidState,
    loads: &BodyLoads,
    dt: f64,
    next: &RigidState,
) -> Option<f64> {
    if !same_bits(next, s) {
        *memo = None;
        return None;
    }
    let r = Rest {
        key: key.unwrap_or_else(|| Key::of(model, s, loads, dt)),
        normal_n: model.evaluate_loads(next, loads).normal_n,
    };
    match memo.as_deref_mut() {
        Some(old) => *old = r, // the allocation stays while the body stays at rest
        None => *memo = Some(Box::new(r)),
    }
    Some(r.normal_n)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Params;

    #[test]
    fn the_key_tells_every_input_bit_apart() {
        let m = RigidModel::new(&Params::default());
        let s = RigidState::default();
        let l = m.body_loads(&Default::default(), &Default::default());
        let k = Key::of(&m, &s, &l, 1e-3);
        assert_eq!(k, Key::of(&m, &s, &l, 1e-3));
        let mut neg = s;
        neg.v_n.x = -0.0;
        assert_ne!(k, Key::of(&m, &neg, &l, 1e-3), "-0 is not 0");
        assert_ne!(k, Key::of(&m, &s, &l, 2e-3), "the step");
        let mut wind = l;
        wind.wind_n.y = 1e-300;
        assert_ne!(k, Key::of(&m, &s, &wind, 1e-3), "the loads");
        let air = RigidModel { ground: false, ..m };
        assert_ne!(k, Key::of(&air, &s, &l, 1e-3), "the constants");
        let mut q = s;
        q.q_nb.k = 1e-17;
        assert!(!same_bits(&s, &q) && same_bits(&s, &s));
    }
}
