//! `coaxsim.fit_thrust` and `coaxsim.fit_tf`: the fits of `coaxsim fit` on numpy arrays.

use coaxsim::fit::tfest::estimate;
use coaxsim::fit::thrust::fit;
use coaxsim::fit::{fit_percent, Order, ThrustData};
use numpy::{IntoPyArray, PyReadonlyArray1};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert::{self, value_error};

fn slice<'a>(a: &'a PyReadonlyArray1<'_, f64>, what: &str) -> PyResult<&'a [f64]> {
    a.as_slice()
        .map_err(|_| value_error(format!("{what}: expected a contiguous float64 array")))
}

/// Fits thrust (N, the pair's total) against rotor speed (rpm) as `coaxsim fit thrust`, and
/// the torque coefficient when `torque` (N·m, one rotor) is given. Returns a dict with the JSON
/// line's keys: the model that flies at the top (`thrust_quadratic_n_per_rpm2` = C·k,
/// `thrust_linear_n_per_rpm` = D, `correction`, `residual_mean_n`, `residual_max_n`, `r2`, ...),
/// eq 3.22's regression under `eq3_22` (a dict: `quadratic`, `quadratic_se`, `r2`), and
/// `fitted` (the model that flies at each speed, an array).
#[pyfunction]
#[pyo3(signature = (rpm, thrust, torque=None, params=None, linear=false))]
pub fn fit_thrust<'py>(
    py: Python<'py>,
    rpm: PyReadonlyArray1<'_, f64>,
    thrust: PyReadonlyArray1<'_, f64>,
    torque: Option<PyReadonlyArray1<'_, f64>>,
    params: Option<&Bound<'_, PyAny>>,
    linear: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let p = convert::params(params, "realistic")?;
    let (w, f) = (slice(&rpm, "rpm")?, slice(&thrust, "thrust")?);
    if w.len() != f.len() {
        return Err(value_error(format!(
            "rpm has {} values, thrust {}",
            w.len(),
            f.len()
        )));
    }
    for (name, v) in [("rpm", w), ("thrust", f)] {
        if let Some(i) = v
            .iter()
            .position(|x| !x.is_finite() || (name == "rpm" && *x < 0.0))
        {
            return Err(value_error(format!(
                "{name}[{i}] = {}: expected a finite value{}",
                v[i],
                if name == "rpm" { " ≥ 0" } else { "" }
            )));
        }
    }
    let q = match &torque {
        None => None,
        Some(t) => Some(slice(t, "torque")?.to_vec()),
    };
    let data = ThrustData {
        rpm: w.to_vec(),
        thrust: f.to_vec(),
        torque: q,
    };
    let r = fit(&data, &p, linear).map_err(value_error)?;
    let d = PyDict::new(py);
    d.set_item("points", r.points)?;
    d.set_item(
        "thrust_quadratic_n_per_rpm2",
        r.correction.value * r.pair_coefficient,
    )?;
    d.set_item("thrust_linear_n_per_rpm", r.linear_term.value)?;
    d.set_item("correction", r.correction.value)?;
    d.set_item("correction_ci95", r.correction.ci95)?;
    d.set_item("linear_ci95", r.linear_term.ci95)?;
    d.set_item("pair_coefficient_n_per_rpm2", r.pair_coefficient)?;
    let eq3_22 = PyDict::new(py);
    eq3_22.set_item("quadratic", r.regression.value)?;
    eq3_22.set_item("quadratic_se", r.regression.se)?;
    eq3_22.set_item("r2", r.regression_residuals.r2)?;
    d.set_item("eq3_22", eq3_22)?;
    d.set_item("residual_mean_n", r.model_residuals.mean_abs)?;
    d.set_item("residual_max_n", r.model_residuals.max_abs)?;
    d.set_item("r2", r.model_residuals.r2)?;
    d.set_item("torque_coeff_nm_per_rpm2", r.torque.map(|(k, _)| k.value))?;
    let fitted: Vec<f64> = w
        .iter()
        .map(|x| r.correction.value * r.pair_coefficient * x * x + r.linear_term.value * x)
        .collect();
    d.set_item("fitted", fitted.into_pyarray(py))?;
    Ok(d)
}

/// Fits transfer functions from input `u` to output `y` sampled every `dt` s as `coaxsim fit
/// tf`, one per order in `orders` ("5:4" or a list); with `validate=(u2, y2, dt2)` also each
/// model's validation fit. Returns a list of dicts: `poles`, `zeros` (counts), `num`, `den`
/// (arrays, highest power first), `estimation_fit`, `validation_fit` (%), `pole_values`,
/// `zero_values` (complex arrays), `dc_gain`, `stable`, `minimum_phase`.
#[pyfunction]
#[pyo3(signature = (u, y, dt, orders="5:4", validate=None))]
pub fn fit_tf<'py>(
    py: Python<'py>,
    u: PyReadonlyArray1<'_, f64>,
    y: PyReadonlyArray1<'_, f64>,
    dt: f64,
    orders: &str,
    validate: Option<(PyReadonlyArray1<'_, f64>, PyReadonlyArray1<'_, f64>, f64)>,
) -> PyResult<Vec<Bound<'py, PyDict>>> {
    let orders = Order::parse_list(orders).map_err(value_error)?;
    let (u, y) = (slice(&u, "u")?.to_vec(), slice(&y, "y")?.to_vec());
    if u.len() != y.len() {
        return Err(value_error(format!(
            "u has {} values, y {}",
            u.len(),
            y.len()
        )));
    }
    let val = match &validate {
        None => None,
        Some((a, b, d)) => Some((
            slice(a, "validate u")?.to_vec(),
            slice(b, "validate y")?.to_vec(),
            *d,
        )),
    };
    let mut out = Vec::new();
    for o in orders {
        let e = py.detach(|| estimate(&u, &y, dt, o)).map_err(value_error)?;
        let d = PyDict::new(py);
        d.set_item("poles", o.poles)?;
        d.set_item("zeros", o.zeros)?;
        d.set_item("num", e.tf.num.clone().into_pyarray(py))?;
        d.set_item("den", e.tf.den.clone().into_pyarray(py))?;
        d.set_item("estimation_fit", e.estimation_fit)?;
        let vf = val
            .as_ref()
            .map(|(a, b, d)| fit_percent(b, &e.tf.simulate(a, *d)));
        d.set_item("validation_fit", vf)?;
        let c = |v: Vec<nalgebra::Complex<f64>>| {
            v.iter()
                .map(|z| numpy::Complex64::new(z.re, z.im))
                .collect::<Vec<_>>()
        };
        d.set_item("pole_values", c(e.tf.poles()).into_pyarray(py))?;
        d.set_item("zero_values", c(e.tf.zeros()).into_pyarray(py))?;
        d.set_item("dc_gain", e.tf.dc_gain())?;
        d.set_item("stable", e.tf.is_stable())?;
        d.set_item("minimum_phase", e.tf.is_minimum_phase())?;
        out.push(d);
    }
    Ok(out)
}
