//! The thesis's linear design and the gain presets.
//!
//! The planar model linearised at hover splits into a vertical block (Ft → ÿ; states y, ẏ) and a
//! horizontal/tilt block (ψ → ẍ, θ̈; states x, ẋ, θ, θ̇). The thesis's K uses poles {−1.6, −1.8}
//! for the first and {−1.5, −1.7, −1.9, −2.0} for the second (its eq 3.18). Placing
//! each block separately makes the ψ row and the Ft row's y entries unique; the Ft row's x/θ
//! entries (zero in the block design) move no eigenvalue, only eigenvectors.

use nalgebra::{DMatrix, SMatrix};

use super::analysis::{ctrb, eigenvalues, obsv, rank};
use super::lqr::{lqr, Lqr};
use super::place::{ackermann, place, PlaceError, Placement};
use crate::model::linearize::jacobian;
use crate::model::{Params, PlanarDisturbance, PlanarModel};

/// A 2 × 6 planar gain: rows (Ft, ψ), columns (x, ẋ, y, ẏ, θ, θ̇).
pub type Gain = SMatrix<f64, 2, 6>;

/// The thesis's printed, rounded gain (eq 3.18 / 4.1).
pub fn thesis_printed() -> Gain {
    Gain::from_row_slice(&[
        -2.11, -3.71, 2.593, 3.061, -21.088, -3.851, //
        -0.007, -0.016, 0.0, 0.0, -0.13, -0.048,
    ])
}

/// MATLAB `place`'s gain for the thesis's A, B and poles at full precision (see the README, "Control design and gains").
pub fn thesis_matlab() -> Gain {
    Gain::from_row_slice(&[
        -2.1076910102895,
        -3.7103251775038,
        2.5930687978628,
        3.0606493781247,
        -21.0881251621685,
        -3.8512472764458,
        -0.0068379581153,
        -0.0156001988199,
        3.195476e-7,
        1.899603e-7,
        -0.1299116945969,
        -0.0481043143835,
    ])
}

/// A named gain preset or a design rule.
#[derive(Debug, Clone, PartialEq)]
pub enum GainSpec {
    /// Designed from the parameters: block design at `controller.poles_*`, or LQR with
    /// `controller.lqr_*` when `controller.design = "lqr"`.
    Computed,
    /// The thesis's rounded K.
    ThesisPrinted,
    /// MATLAB's full-precision K.
    ThesisMatlab,
    /// KNV robust placement of the full 6-state system at these poles.
    Knv(Vec<f64>),
    /// Block design with these poles: (y poles, x–θ poles).
    Block([f64; 2], [f64; 4]),
    /// LQR with diagonal weights Q (6) and R (2).
    Lqr([f64; 6], [f64; 2]),
}

impl GainSpec {
    /// Parses a preset name: `computed`, `thesis-printed`, `thesis-matlab`.
    pub fn preset(name: &str) -> Option<GainSpec> {
        match name {
            "computed" => Some(GainSpec::Computed),
            "thesis-printed" => Some(GainSpec::ThesisPrinted),
            "thesis-matlab" => Some(GainSpec::ThesisMatlab),
            _ => None,
        }
    }

    /// Short label for tables and plots.
    pub fn label(&self) -> String {
        match self {
            GainSpec::Computed => "computed".into(),
            GainSpec::ThesisPrinted => "thesis-printed".into(),
            GainSpec::ThesisMatlab => "thesis-matlab".into(),
            GainSpec::Knv(p) => format!("knv{p:?}"),
            GainSpec::Block(y, x) => format!("block{y:?}{x:?}"),
            GainSpec::Lqr(q, r) => format!("lqr{q:?}{r:?}"),
        }
    }
}

/// The linear model at hover and facts about it.
#[derive(Debug, Clone)]
pub struct LinearModel {
    /// State matrix, 6 × 6.
    pub a: DMatrix<f64>,
    /// Input matrix, 6 × 2.
    pub b: DMatrix<f64>,
    /// Rank of the controllability matrix.
    pub ctrb_rank: usize,
    /// Rank of the observability matrix with C = I (every state measured).
    pub obsv_rank: usize,
    /// Rank of the observability matrix with the thesis's output matrix C of eq 3.14
    /// ([`thesis_output_matrix`]: y₁ = x + θ, y₂ = y).
    pub obsv_rank_thesis_c: usize,
}

/// The thesis's output matrix C of eq 3.14 (2 × 6): y₁ = x₁ + x₅ (x + θ), y₂ = x₃ (y).
pub fn thesis_output_matrix() -> DMatrix<f64> {
    let mut c = DMatrix::zeros(2, 6);
    c[(0, 0)] = 1.0;
    c[(0, 4)] = 1.0;
    c[(1, 2)] = 1.0;
    c
}

/// The planar model linearised at hover (Ft = m g, all else 0) in closed form (Appendix C):
/// `A[1][4] = g`, `B[1][1] = −g`, `B[3][0] = 1/m`, `B[5][1] = −m g d / I`, the rest the
/// integrator chain. The design uses this exact form: the closed-loop eigenvalues are so
/// sensitive to A, B and K (see the README, "Control design and gains") that finite-difference noise of 1e-10 would show.
pub fn hover_linearisation(p: &Params) -> (DMatrix<f64>, DMatrix<f64>) {
    let v = &p.vehicle;
    let (m, g) = (v.mass, v.gravity);
    let mut a = DMatrix::zeros(6, 6);
    a[(0, 1)] = 1.0;
    a[(1, 4)] = g;
    a[(2, 3)] = 1.0;
    a[(4, 5)] = 1.0;
    let mut b = DMatrix::zeros(6, 2);
    b[(1, 1)] = -g;
    b[(3, 0)] = 1.0 / m;
    b[(5, 1)] = -m * g * v.thrust_arm / v.inertia_yy;
    (a, b)
}

/// Numerical Jacobians of the planar model (no ground contact) at hover; equal to
/// [`hover_linearisation`] to about 1e-9 (tested).
pub fn hover_jacobian(p: &Params) -> (DMatrix<f64>, DMatrix<f64>) {
    let model = PlanarModel {
        ground: false,
        ..PlanarModel::new(p)
    };
    let (a, b) = jacobian::<6, 2>(
        |x, u| model.derivative(x, *u, &PlanarDisturbance::default()),
        &[0.0; 6],
        &[p.hover_thrust(), 0.0],
    );
    (
        DMatrix::from_column_slice(6, 6, a.as_slice()),
        DMatrix::from_column_slice(6, 2, b.as_slice()),
    )
}

/// The linear model at hover with its controllability and observability ranks.
pub fn linear_model(p: &Params) -> LinearModel {
    let (a, b) = hover_linearisation(p);
    let ctrb_rank = rank(&ctrb(&a, &b));
    let obsv_rank = rank(&obsv(&a, &DMatrix::identity(6, 6)));
    let obsv_rank_thesis_c = rank(&obsv(&a, &thesis_output_matrix()));
    LinearModel {
        a,
        b,
        ctrb_rank,
        obsv_rank,
        obsv_rank_thesis_c,
    }
}

/// Block design: y block and x–θ block placed separately (Ackermann on each).
pub fn block_design(
    lin: &LinearModel,
    poles_y: [f64; 2],
    poles_xt: [f64; 4],
) -> Result<Gain, PlaceError> {
    let idx_y = [2usize, 3];
    let idx_x = [0usize, 1, 4, 5];
    let sub = |m: &DMatrix<f64>, rows: &[usize], cols: &[usize]| {
        DMatrix::from_fn(rows.len(), cols.len(), |i, j| m[(rows[i], cols[j])])
    };
    let ky = ackermann(
        &sub(&lin.a, &idx_y, &idx_y),
        &sub(&lin.b, &idx_y, &[0]),
        &poles_y,
    )?;
    let kx = ackermann(
        &sub(&lin.a, &idx_x, &idx_x),
        &sub(&lin.b, &idx_x, &[1]),
        &poles_xt,
    )?;
    let mut k = Gain::zeros();
    for (j, &c) in idx_y.iter().enumerate() {
        k[(0, c)] = ky[(0, j)];
    }
    for (j, &c) in idx_x.iter().enumerate() {
        k[(1, c)] = kx[(0, j)];
    }
    Ok(k)
}

/// Full-system KNV placement.
pub fn knv_design(lin: &LinearModel, poles: &[f64]) -> Result<(Gain, Placement), PlaceError> {
    let pl = place(&lin.a, &lin.b, poles, 100)?;
    Ok((Gain::from_column_slice(pl.k.as_slice()), pl))
}

/// LQR design with diagonal weights (initial gain: the block design at the parameter poles).
pub fn lqr_design(
    lin: &LinearModel,
    p: &Params,
    q: [f64; 6],
    r: [f64; 2],
) -> Result<(Gain, Lqr), PlaceError> {
    let k0 = block_design(lin, p.controller.poles_y, p.controller.poles_xtheta)?;
    let k0 = DMatrix::from_column_slice(2, 6, k0.as_slice());
    let qm = DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(&q));
    let rm = DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(&r));
    let sol = lqr(&lin.a, &lin.b, &qm, &rm, &k0)?;
    Ok((Gain::from_column_slice(sol.k.as_slice()), sol))
}

/// Resolves a gain spec against a parameter set.
pub fn resolve(spec: &GainSpec, p: &Params) -> Result<Gain, PlaceError> {
    let lin = linear_model(p);
    match spec {
        GainSpec::Computed => match p.controller.design {
            crate::model::Design::Poles => {
                block_design(&lin, p.controller.poles_y, p.controller.poles_xtheta)
            }
            crate::model::Design::Lqr => {
                lqr_design(&lin, p, p.controller.lqr_q, p.controller.lqr_r).map(|r| r.0)
            }
        },
        GainSpec::ThesisPrinted => Ok(thesis_printed()),
        GainSpec::ThesisMatlab => Ok(thesis_matlab()),
        GainSpec::Knv(poles) => knv_design(&lin, poles).map(|r| r.0),
        GainSpec::Block(y, x) => block_design(&lin, *y, *x),
        GainSpec::Lqr(q, r) => lqr_design(&lin, p, *q, *r).map(|r| r.0),
    }
}

/// Closed-loop eigenvalues `eig(A − B K)`.
pub fn closed_loop_eigenvalues(lin: &LinearModel, k: &Gain) -> Vec<nalgebra::Complex<f64>> {
    let kd = DMatrix::from_column_slice(2, 6, k.as_slice());
    eigenvalues(&(&lin.a - &lin.b * kd))
}
