//! Thrust and torque against rotor speed from a test stand (thesis section 3.3):
//!
//! - eq 3.22's regression through the origin, `F = a·ω²` (N, ω in rpm; the thesis found
//!   a = 1e-6 N/rpm²), and with `linear` also `F = a₂·ω² + a₁·ω`;
//! - eq 3.25's correction against disc theory, `F = C·k·ω² + D·ω` with `k = 2·(2/3600)·ρ·A·s²`
//!   the ideal coaxial pair's coefficient (eq 3.21) from the vehicle's rotor geometry and air
//!   density: C and D are the least-squares solution in that basis (so C = a₂/k, D = a₁), which
//!   is what `rotor.thrust_correction` and `rotor.thrust_linear` hold;
//! - with a torque column, the drag torque of one rotor `Q = k_q·ω²` (N·m), which is
//!   `rotor.drag_torque_coeff`.
//!
//! The recording is of the coaxial pair at one common speed: `rpm` is that speed and `thrust`
//! the pair's total, as on the thesis's stand.

use serde::Serialize;

use super::regress::{least_squares, Coefficient, Residuals};
use super::table::Table;
use super::FitError;
use crate::model::Params;

/// A test-stand recording: rotor speed (rpm, ≥ 0), total thrust (N) and, when recorded, one
/// rotor's drag torque (N·m).
#[derive(Debug, Clone, PartialEq)]
pub struct ThrustData {
    /// Common rotor speed, rpm.
    pub rpm: Vec<f64>,
    /// Total thrust of the pair, N.
    pub thrust: Vec<f64>,
    /// Drag torque of one rotor, N·m.
    pub torque: Option<Vec<f64>>,
}

impl ThrustData {
    /// Reads the `rpm`, `thrust` and optional `torque` columns of `table`.
    pub fn from_table(table: &Table) -> Result<Self, FitError> {
        let rpm = table
            .column("rpm")?
            .at_least(0.0, "rotor speeds are rpm ≥ 0")?;
        let thrust = table.column("thrust")?;
        let torque = if table.has("torque") {
            Some(table.column("torque")?.values)
        } else {
            None
        };
        let d = ThrustData {
            rpm: rpm.values,
            thrust: thrust.values,
            torque,
        };
        d.check()?;
        Ok(d)
    }

    /// Refuses data no fit can use: a constant speed or a constant thrust.
    pub fn check(&self) -> Result<(), FitError> {
        let lo = self.rpm.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = self.rpm.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        if self.rpm.len() >= 2 && lo == hi {
            return Err(FitError::IllPosed(format!(
                "the rpm column is constant ({lo} rpm): a fit needs several speeds"
            )));
        }
        if self.rpm.iter().any(|v| !v.is_finite() || *v < 0.0) {
            return Err(FitError::IllPosed(
                "rotor speeds must be finite rpm ≥ 0".into(),
            ));
        }
        if self.thrust.iter().any(|v| !v.is_finite()) {
            return Err(FitError::IllPosed("thrust values must be finite".into()));
        }
        Ok(())
    }
}

/// The regression with a linear term, `F = a₂·ω² + a₁·ω`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LinearRegression {
    /// a₂, N/rpm².
    pub quadratic: Coefficient,
    /// a₁, N/rpm.
    pub linear: Coefficient,
    /// Its residuals, N.
    pub residuals: Residuals,
}

/// Everything `coaxsim fit thrust` reports.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ThrustFit {
    /// Rows used.
    pub points: usize,
    /// Eq 3.22: `F = a·ω²`, a in N/rpm².
    pub regression: Coefficient,
    /// The regression's residuals, N.
    pub regression_residuals: Residuals,
    /// With `linear`: `F = a₂·ω² + a₁·ω`.
    pub with_linear: Option<LinearRegression>,
    /// The ideal coaxial pair's coefficient k of eq 3.21, N/rpm², from the parameters.
    pub pair_coefficient: f64,
    /// Eq 3.25's correction C (dimensionless).
    pub correction: Coefficient,
    /// Eq 3.25's linear term D, N/rpm.
    pub linear_term: Coefficient,
    /// The corrected model's residuals, N: what the simulator flies with C and D.
    pub model_residuals: Residuals,
    /// With a torque column: k_q, N·m/rpm², and its residuals, N·m.
    pub torque: Option<(Coefficient, Residuals)>,
}

/// Fits `data` against the rotor geometry and air density of `p`.
pub fn fit(data: &ThrustData, p: &Params, linear: bool) -> Result<ThrustFit, FitError> {
    data.check()?;
    let r = &p.rotor;
    let k = 2.0 * (2.0 / 3600.0) * r.air_density * r.disc_area * r.blade_pitch * r.blade_pitch;
    let w2: Vec<f64> = data.rpm.iter().map(|w| w * w).collect();
    let (a, fit_a) = least_squares(std::slice::from_ref(&w2), &data.thrust, &["rpm²"])?;
    let kw2: Vec<f64> = w2.iter().map(|v| k * v).collect();
    let (cd, fit_cd) = least_squares(&[kw2, data.rpm.clone()], &data.thrust, &["rpm²", "rpm"])?;
    let model_residuals = Residuals::of(&data.thrust, &fit_cd);
    let with_linear = linear.then(|| LinearRegression {
        quadratic: cd[0].scaled(k),
        linear: cd[1],
        residuals: model_residuals,
    });
    let torque = match &data.torque {
        None => None,
        Some(q) => {
            let (kq, fit_q) = least_squares(std::slice::from_ref(&w2), q, &["rpm²"])?;
            Some((kq[0], Residuals::of(q, &fit_q)))
        }
    };
    Ok(ThrustFit {
        points: data.rpm.len(),
        regression: a[0],
        regression_residuals: Residuals::of(&data.thrust, &fit_a),
        with_linear,
        pair_coefficient: k,
        correction: cd[0],
        linear_term: cd[1],
        model_residuals,
        torque,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eq_3_22_gives_back_its_coefficient() {
        let rpm: Vec<f64> = (0..=45).map(|i| 100.0 * f64::from(i)).collect();
        let thrust = rpm.iter().map(|w| 1e-6 * w * w).collect();
        let d = ThrustData {
            rpm,
            thrust,
            torque: None,
        };
        let f = fit(&d, &Params::default(), true).unwrap();
        assert_eq!(format!("{:.3e}", f.regression.value), "1.000e-6");
        assert!((f.regression.value - 1e-6).abs() < 1e-20);
        assert!(f.linear_term.value.abs() < 1e-15);
        let q = f.with_linear.unwrap().quadratic.value;
        assert!((q - 1e-6).abs() < 1e-18, "{q}");
    }

    #[test]
    fn constant_speed_is_refused() {
        let d = ThrustData {
            rpm: vec![3000.0; 5],
            thrust: vec![1.0, 2.0, 3.0, 4.0, 5.0],
            torque: None,
        };
        let e = fit(&d, &Params::default(), false).unwrap_err();
        assert_eq!(
            e.to_string(),
            "the rpm column is constant (3000 rpm): a fit needs several speeds"
        );
    }
}
