//! The batched plant: a fleet's vehicles stepped `N` at a time by one kernel whose numbers sit
//! in lanes ([`lanes`]), so that one vector instruction moves 4 vehicles (AVX2; 2 with SSE2
//! alone, 8 with AVX-512) — with exactly the bits each [`Vehicle`] gets stepped by itself.
//!
//! A step of a group of vehicles: the actuators and the thrust model in lanes when every
//! vehicle's take the plain path (`actuate`; else each by the scalar code), the loads on the
//! bodies in lanes ([`loads`]); the resting memo of each ([`crate::model::rest`]); the rigid
//! bodies' RK4 step in lanes ([`rigid`], the bulk of the arithmetic); then each vehicle's
//! projection, landed flag and battery ([`Vehicle::finish`]). Lanes without a vehicle
//! (the end of a fleet that is not a multiple of `N`, or a vehicle that does not step this
//! time) compute on a copy of another lane and are dropped: the tail is the same kernel,
//! masked.
//!
//! The lanes are `f64` (one), SSE2 registers (two, every x86-64 CPU) or AVX
//! registers (four, where the CPU has AVX2: found at run time, the kernel being compiled for
//! both). Which one runs changes the speed, never the bits (the tests compare every width
//! against the scalar vehicle).

mod actuate;
pub mod lanes;
pub mod loads;
pub mod rigid;
#[cfg(target_arch = "x86_64")]
mod x86;

use super::actuators::ActuatorState;
use super::rest;
use super::rigid::{AirframeInput, BodyLoads, RigidModel, RigidState};
use super::{Command, Disturbance, Vehicle};

/// How many vehicles the kernel steps together.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Width {
    /// One at a time (the scalar kernel).
    One,
    /// Two (an SSE2 register).
    Two,
    /// Four (an AVX register where the CPU has AVX2, two SSE2 registers elsewhere).
    Four,
}

impl Width {
    /// The width the batched plant uses: four lanes (docs/PERFORMANCE.md).
    pub fn auto() -> Width {
        Width::Four
    }

    /// The lanes of this width.
    pub fn lanes(self) -> usize {
        match self {
            Width::One => 1,
            Width::Two => 2,
            Width::Four => 4,
        }
    }

    /// The width of `lanes` lanes (1, 2 or 4).
    pub fn of(lanes: usize) -> Option<Width> {
        Some(match lanes {
            1 => Width::One,
            2 => Width::Two,
            4 => Width::Four,
            _ => return None,
        })
    }
}

/// One vehicle's part in a batched step: the vehicle, its command and its disturbance, for one
/// step of its `dt`.
pub type Staged<'a> = (&'a mut Vehicle, Command, Disturbance);

/// Steps every item's vehicle once, `width` at a time, in the items' order: `stage` says what
/// each item steps (its vehicle, command and disturbance; `None`: nothing this time), and is
/// called once per item, in order, before the item's vehicle moves. Each vehicle ends where
/// [`Vehicle::step`] would have taken it, to the bit.
pub fn step_all<T>(
    items: &mut [T],
    width: Width,
    mut stage: impl FnMut(&mut T) -> Option<Staged<'_>>,
) {
    match width {
        Width::One => groups::<T, 1>(items, &mut stage),
        Width::Two => groups::<T, 2>(items, &mut stage),
        Width::Four => groups::<T, 4>(items, &mut stage),
    }
}

/// Vehicles stepped by themselves: every one of `vehicles` with its command and disturbance.
pub fn step_vehicles(
    vehicles: &mut [Vehicle],
    cmds: &[Command],
    dists: &[Disturbance],
    width: Width,
) {
    let mut i = 0;
    step_all(vehicles, width, |v| {
        let (c, d) = (cmds.get(i).copied()?, dists.get(i).copied()?);
        i += 1;
        Some((v, c, d))
    });
}

/// Full groups of `N`, then the rest in groups of two, then a last one by the scalar step (a
/// lone vehicle is not stepped in four lanes, three of them idle; [`Width::One`] steps each in
/// one lane of the kernel, which the tests compare).
fn groups<T, const N: usize>(
    items: &mut [T],
    stage: &mut impl FnMut(&mut T) -> Option<Staged<'_>>,
) {
    let mut chunks = items.chunks_exact_mut(N);
    for chunk in &mut chunks {
        group::<T, N>(chunk, stage);
    }
    let rest = chunks.into_remainder();
    let mut pairs = rest.chunks_exact_mut(2);
    if N > 2 {
        for pair in &mut pairs {
            group::<T, 2>(pair, stage);
        }
    }
    for one in pairs.into_remainder() {
        if N == 1 {
            group::<T, 1>(std::slice::from_mut(one), stage);
        } else if let Some((v, cmd, dist)) = stage(one) {
            // A lone vehicle at the end of wider groups: the scalar step (the same bits, and
            // faster than one lane of the kernel).
            v.step(&cmd, &dist);
        }
    }
}

/// One step of the vehicles `stage` gives for `chunk` (at most `N` items).
fn group<T, const N: usize>(chunk: &mut [T], stage: &mut impl FnMut(&mut T) -> Option<Staged<'_>>) {
    let mut it = chunk.iter_mut();
    let mut lanes: [Option<Staged<'_>>; N] =
        std::array::from_fn(|_| it.next().and_then(&mut *stage));
    let Some(first) = lanes.iter().position(Option::is_some) else {
        return;
    };
    // A lane without a vehicle computes on the first vehicle's numbers.
    let of: [usize; N] = std::array::from_fn(|i| if lanes[i].is_some() { i } else { first });
    let mut dt = [0.0; N];
    // The actuators: in lanes when every vehicle's take the plain path, else one by one.
    let mut plain = [None; N];
    for (i, lane) in lanes.iter_mut().enumerate() {
        if let Some((v, cmd, _)) = lane {
            dt[i] = v.dt();
            v.actuators.supply = v.battery.supply_ratio;
            plain[i] = v.actuators.plain_lags(cmd, dt[i]);
        }
    }
    let dt: [f64; N] = std::array::from_fn(|i| dt[of[i]]);
    if (0..N).all(|i| lanes[i].is_none() || plain[i].is_some()) {
        let mut acts = [ActuatorState::default(); N];
        {
            let l: [actuate::Plain<'_>; N] = std::array::from_fn(|i| {
                let (v, cmd) = staged_at(&lanes, of[i]);
                (&v.actuators, &v.act, cmd, plain[of[i]].unwrap_or_default())
            });
            dispatch::actuators(&l, &dt, &mut acts);
        }
        for (lane, a) in lanes.iter_mut().zip(acts) {
            if let Some((v, _, _)) = lane {
                v.act = a;
            }
        }
    } else {
        for (i, lane) in lanes.iter_mut().enumerate() {
            if let Some((v, cmd, _)) = lane {
                v.act = v.actuators.step(&v.act, cmd, dt[i]);
            }
        }
    }
    let mut inputs = [(AirframeInput::default(), Disturbance::default()); N];
    for (i, lane) in lanes.iter_mut().enumerate() {
        if let Some((v, _, dist)) = lane {
            inputs[i] = (v.act.out, v.wind_with(dist));
        }
    }
    let mut loads = [BodyLoads::default(); N];
    {
        let model: [&RigidModel; N] = std::array::from_fn(|i| &staged_at(&lanes, of[i]).0.model);
        let u: [AirframeInput; N] = std::array::from_fn(|i| inputs[of[i]].0);
        let w: [Disturbance; N] = std::array::from_fn(|i| inputs[of[i]].1);
        if !dispatch::body_loads(&model, &u, &w, &mut loads) {
            // A gimbal angle beyond the sine kernels: the scalar loads, as `Vehicle::begin`.
            for i in 0..N {
                loads[i] = model[i].body_loads(&u[i], &w[i]);
            }
        }
    }
    // The ground normal force of a body the resting memo says stays where it is, N.
    let mut recalled: [Option<f64>; N] = [None; N];
    for (i, lane) in lanes.iter_mut().enumerate() {
        if let Some((v, _, _)) = lane {
            let (memo, model, s) = v.parts();
            recalled[i] = rest::recall(memo, model, s, &loads[i], dt[i]).1;
        }
    }
    let moving = (0..N).any(|i| lanes[i].is_some() && recalled[i].is_none());
    if !moving {
        for (i, lane) in lanes.iter_mut().enumerate() {
            if let (Some((v, _, _)), Some(n)) = (lane, recalled[i]) {
                let s = v.state;
                v.finish(s, Some(n), loads[i], dt[i]);
                v.time_s = v.steps as f64 * dt[i];
            }
        }
        return;
    }
    let mut next = [RigidState::default(); N];
    {
        let body: [(&RigidModel, &RigidState); N] = std::array::from_fn(|i| {
            let v = staged_at(&lanes, of[i]).0;
            (&v.model, &v.state)
        });
        dispatch::rigid_step(&body, &loads, &dt, &mut next);
    }
    for (i, lane) in lanes.iter_mut().enumerate() {
        let Some((v, _, _)) = lane else {
            continue;
        };
        let (state, normal_n) = match recalled[i] {
            Some(n) => (v.state, Some(n)),
            None => {
                let (mut n, s) = (next[i], v.state);
                let (memo, model, _) = v.parts();
                model.project(&mut n);
                // The memo is formed again here when the body came to rest (rarely).
                (
                    n,
                    rest::remember(memo, None, model, &s, &loads[i], dt[i], &n),
                )
            }
        };
        v.finish(state, normal_n, loads[i], dt[i]);
        v.time_s = v.steps as f64 * dt[i];
    }
}

/// The vehicle and command of lane `i`, which `of` maps only to lanes with a vehicle.
#[inline(always)]
fn staged_at<'a>(lanes: &'a [Option<Staged<'_>>], i: usize) -> (&'a Vehicle, &'a Command) {
    match &lanes[i] {
        Some((v, cmd, _)) => (v, cmd),
        None => unreachable!("`of` maps every lane to one with a vehicle"),
    }
}

#[allow(unsafe_code)]
mod dispatch {
    //! The rigid step in the registers this CPU has.
    use super::rigid::{self, Bodies};
    use super::{actuate, loads};
    use crate::model::actuators::ActuatorState;
    use crate::model::rigid::{AirframeInput, BodyLoads, Disturbance, RigidModel, RigidState};

    /// [`actuate::step`] of `N` lanes, in the registers as [`rigid_step`] picks them.
    #[inline]
    pub fn actuators<const N: usize>(
        lanes: &[actuate::Plain<'_>; N],
        dt: &[f64; N],
        out: &mut [ActuatorState; N],
    ) {
        #[cfg(target_arch = "x86_64")]
        {
            use super::x86::X2;
            if N == 4 && std::arch::is_x86_feature_detected!("avx2") {
                // SAFETY: the CPU has AVX2 (checked just above), which `avx2_actuators` is
                // compiled for.
                unsafe { avx2_actuators(lanes, dt, out) };
                return;
            }
            if N.is_multiple_of(2) {
                for k in (0..N).step_by(2) {
                    actuate::step::<X2>(&lanes[k..], &dt[k..], &mut out[k..]);
                }
                return;
            }
        }
        for k in 0..N {
            actuate::step::<f64>(&lanes[k..], &dt[k..], &mut out[k..]);
        }
    }

    /// Four lanes' actuators in AVX registers.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn avx2_actuators(lanes: &[actuate::Plain<'_>], dt: &[f64], out: &mut [ActuatorState]) {
        actuate::step::<super::x86::X4>(lanes, dt, out)
    }

    /// [`loads::body_loads`] of `N` lanes, in the registers as [`rigid_step`] picks them;
    /// false when a gimbal angle is beyond the sine kernels (nothing written then).
    #[inline]
    pub fn body_loads<const N: usize>(
        model: &[&RigidModel; N],
        u: &[AirframeInput; N],
        w: &[Disturbance; N],
        out: &mut [BodyLoads; N],
    ) -> bool {
        #[cfg(target_arch = "x86_64")]
        {
            use super::x86::X2;
            if N == 4 && std::arch::is_x86_feature_detected!("avx2") {
                // SAFETY: the CPU has AVX2 (checked just above), which `avx2_loads` is
                // compiled for.
                return unsafe { avx2_loads(model, u, w, out) };
            }
            if N.is_multiple_of(2) {
                return (0..N).step_by(2).all(|k| {
                    loads::body_loads::<X2>(&model[k..], &u[k..], &w[k..], &mut out[k..])
                });
            }
        }
        (0..N).all(|k| loads::body_loads::<f64>(&model[k..], &u[k..], &w[k..], &mut out[k..]))
    }

    /// Four lanes' loads in AVX registers.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn avx2_loads(
        model: &[&RigidModel],
        u: &[AirframeInput],
        w: &[Disturbance],
        out: &mut [BodyLoads],
    ) -> bool {
        loads::body_loads::<super::x86::X4>(model, u, w, out)
    }

    /// [`rigid::step`] of `N` lanes (1, 2 or 4): in AVX registers when `N` is 4 and the CPU
    /// has AVX2, in SSE2 registers two by two otherwise. The same bits from each.
    #[inline]
    pub fn rigid_step<const N: usize>(
        body: &[(&RigidModel, &RigidState); N],
        loads: &[BodyLoads; N],
        dt: &[f64; N],
        out: &mut [RigidState; N],
    ) {
        #[cfg(target_arch = "x86_64")]
        {
            use super::x86::X2;
            if N == 4 && std::arch::is_x86_feature_detected!("avx2") {
                // SAFETY: the CPU has AVX2 (checked just above), which `avx2` is compiled for.
                unsafe { avx2(body, loads, dt, out) };
                return;
            }
            if N.is_multiple_of(2) {
                for k in (0..N).step_by(2) {
                    rigid::step::<X2>(&body[k..], &loads[k..], &dt[k..], &mut out[k..]);
                }
                return;
            }
        }
        for k in 0..N {
            rigid::step::<f64>(&body[k..], &loads[k..], &dt[k..], &mut out[k..]);
        }
    }

    /// Four lanes in AVX registers.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn avx2(body: &Bodies<'_>, loads: &[BodyLoads], dt: &[f64], out: &mut [RigidState]) {
        rigid::step::<super::x86::X4>(body, loads, dt, out)
    }
}

#[cfg(test)]
mod batch_tests;
