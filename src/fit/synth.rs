//! Recordings made by the simulator's own models, for trying the fits and for testing them:
//! a test-stand thrust sweep of a vehicle's thrust and torque models with Gaussian noise, and a
//! rotor-speed sine sweep through a transfer function (eq 4.4 by default) with noise on the
//! output. Seeded: the same arguments give the same text.

use std::fmt::Write as _;

use rand_chacha::ChaCha8Rng;
use rand_core::SeedableRng;

use crate::model::noise::standard_normal;
use crate::model::sysid;
use crate::model::thrust::ThrustModel;
use crate::model::Params;

/// A thrust sweep: `points` speeds evenly from `lo` to `hi` rpm, both rotors at that speed;
/// the thrust of the pair (N) with noise of `sigma_n` N, and one rotor's drag torque (N·m) with
/// noise of `sigma_nm` N·m. CSV with a header comment saying how it was made.
pub fn thrust_stand(
    p: &Params,
    (lo, hi): (f64, f64),
    points: usize,
    (sigma_n, sigma_nm): (f64, f64),
    seed: u64,
) -> String {
    let m = ThrustModel::new(p);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut out = format!(
        "# Made by coaxsim's thrust model, not measured: the rotor pair at {lo}–{hi} rpm, thrust\n\
         # with Gaussian noise of {sigma_n} N, one rotor's torque with {sigma_nm} N·m, seed {seed}.\n\
         # Model: C = {}, D = {:e} N/rpm, k_q = {:e} N·m/rpm² (eq 3.25).\nrpm,thrust,torque\n",
        p.rotor.thrust_correction, p.rotor.thrust_linear, p.rotor.drag_torque_coeff
    );
    for i in 0..points {
        let w = lo + (hi - lo) * i as f64 / (points.max(2) - 1) as f64;
        let f = m.thrust(w, w) + sigma_n * standard_normal(&mut rng);
        let q = m.kq * w * w + sigma_nm * standard_normal(&mut rng);
        writeln!(out, "{w},{f},{q}").expect("writing to a String");
    }
    out
}

/// A logarithmic sine sweep of rotor speed, `mean ± amplitude` rpm from `f0` to `f1` Hz over
/// `seconds`, sampled every `dt` s, through `num/den` (integrated by RK4 at dt/20 with the sweep
/// evaluated exactly), with Gaussian noise of `noise` times the output's RMS on the output.
#[allow(clippy::too_many_arguments)]
pub fn sine_sweep(
    num: &[f64],
    den: &[f64],
    (mean, amplitude): (f64, f64),
    (f0, f1): (f64, f64),
    seconds: f64,
    dt: f64,
    noise: f64,
    seed: u64,
) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let k = (f1 / f0).ln() / seconds;
    let u = move |t: f64| {
        mean + amplitude * (std::f64::consts::TAU * f0 * ((k * t).exp() - 1.0) / k).sin()
    };
    let clean = sysid::response(num, den, u, seconds, dt / 20.0, dt);
    let rms = (clean.iter().map(|(_, y)| y * y).sum::<f64>() / clean.len() as f64).sqrt();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let t: Vec<f64> = clean.iter().map(|(t, _)| *t).collect();
    let input = t.iter().map(|t| u(*t)).collect();
    let y = clean
        .iter()
        .map(|(_, y)| y + noise * rms * standard_normal(&mut rng))
        .collect();
    (t, input, y)
}

/// [`sine_sweep`] through eq 4.4 as CSV (`t,rpm,thrust`) with a header comment.
pub fn eq_4_4_sweep_csv(
    (f0, f1): (f64, f64),
    seconds: f64,
    dt: f64,
    noise: f64,
    seed: u64,
) -> String {
    let (t, u, y) = sine_sweep(
        &sysid::NUM,
        &sysid::DEN,
        (3000.0, 1000.0),
        (f0, f1),
        seconds,
        dt,
        noise,
        seed,
    );
    let mut out = format!(
        "# Made by coaxsim, not measured: a sine sweep of rotor speed, 3000 ± 1000 rpm from {f0} to\n\
         # {f1} Hz over {seconds} s, through the thesis's eq 4.4 (5 poles, 4 zeros, from rest),\n\
         # with Gaussian noise of {} % of the thrust's RMS, seed {seed}.\nt,rpm,thrust\n",
        noise * 100.0
    );
    for k in 0..t.len() {
        writeln!(out, "{},{:.3},{:.5}", t[k], u[k], y[k]).expect("writing to a String");
    }
    out
}
