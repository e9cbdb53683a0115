//! Transfer-function estimation on recordings made by the simulator: a rotor-speed sine sweep
//! through the thesis's eq 4.4 with 1 % noise gives back eq 4.4 at 5 poles and 4 zeros.

use coaxsim::fit::synth::sine_sweep;
use coaxsim::fit::tfest::estimate;
use coaxsim::fit::{fit_percent, Order};
use coaxsim::model::sysid;

#[test]
fn eq_4_4_is_recovered_from_a_noisy_sine_sweep() {
    let dt = 2.0;
    let (_, u, y) = sine_sweep(
        &sysid::NUM,
        &sysid::DEN,
        (3000.0, 1000.0),
        (1e-4, 0.04),
        40_000.0,
        dt,
        0.01,
        7,
    );
    // Validation: another sweep, other range and noise.
    let (_, uv, yv) = sine_sweep(
        &sysid::NUM,
        &sysid::DEN,
        (2800.0, 800.0),
        (2e-4, 0.03),
        30_000.0,
        dt,
        0.01,
        8,
    );
    let best = estimate(&u, &y, dt, Order { poles: 5, zeros: 4 }).unwrap();
    let val = fit_percent(&yv, &best.tf.simulate(&uv, dt));
    let truth = sysid::poles();
    let got = best.tf.poles();
    eprintln!(
        "5:4 estimation {:.2} % validation {val:.2} %\n{:?}\n{got:?}\n{truth:?}",
        best.estimation_fit, best.tf
    );
    assert!(val >= 95.0, "validation fit {val}");
    for (g, t) in got.iter().zip(&truth) {
        assert!(
            (g - t).norm() <= 0.05 * t.norm(),
            "pole {g} vs eq 4.4's {t}"
        );
    }
    let low = estimate(&u, &y, dt, Order { poles: 1, zeros: 0 }).unwrap();
    let low_val = fit_percent(&yv, &low.tf.simulate(&uv, dt));
    eprintln!(
        "1:0 estimation {:.2} % validation {low_val:.2} %",
        low.estimation_fit
    );
    assert!(
        low_val < val - 5.0,
        "1:0 scores {low_val} against 5:4's {val}"
    );
}
